# SPDX-License-Identifier: GPL-3.0-or-later
morepucks_add_test(test_comm
  SOURCES test_codec.cpp test_link_mock.cpp test_emulator.cpp test_cli_link.cpp
    test_firmware.cpp test_link_stops.cpp test_link_blackout.cpp test_epuck2.cpp test_wifi.cpp test_sensor_aggregator.cpp
  LIBS morepucks::comm
  LABELS comm)

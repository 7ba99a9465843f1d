morepucks_add_test(test_controllers SOURCES test_conformance.cpp test_consensus.cpp test_polygon.cpp test_template.cpp test_weighted.cpp test_connectivity.cpp test_curve.cpp
                   ${PROJECT_SOURCE_DIR}/docs/templates/my_controller.cpp LIBS morepucks::controllers morepucks::sim
                   LABELS controllers)

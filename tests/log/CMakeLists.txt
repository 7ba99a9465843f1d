morepucks_add_test(test_log SOURCES test_csv_writer.cpp test_outputs.cpp test_chart.cpp test_event_log.cpp test_run_metrics.cpp test_line_reader.cpp LIBS morepucks::log opencv_imgcodecs LABELS log)

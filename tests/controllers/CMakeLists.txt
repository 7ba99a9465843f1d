morepucks_add_test(test_controllers SOURCES test_conformance.cpp test_consensus.cpp test_curve.cpp test_template.cpp
                   ${PROJECT_SOURCE_DIR}/docs/templates/my_controller.cpp LIBS morepucks::controllers morepucks::sim
                   LABELS controllers)

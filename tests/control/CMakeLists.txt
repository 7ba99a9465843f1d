morepucks_add_test(test_control SOURCES test_parameters.cpp test_param_fields.cpp test_feedback_linearization.cpp test_graph.cpp test_control_step.cpp LIBS morepucks::sim LABELS control)

morepucks_add_test(test_app SOURCES test_experiment.cpp test_experiment_json.cpp test_experiment_editor.cpp test_control_loop.cpp test_replay.cpp test_one_control_step.cpp test_connectivity_loop.cpp test_run_description.cpp
                   test_odometry_estimator.cpp test_pose_fusion.cpp test_latency_stats.cpp
                   LIBS morepucks::app morepucks::controllers LABELS app)
morepucks_add_test(test_closed_loop SOURCES test_closed_loop.cpp test_run_record.cpp test_odometry_loop.cpp
                   LIBS morepucks::app morepucks::study morepucks::controllers morepucks_test_renderer LABELS app)
add_dependencies(test_closed_loop morepucks_cli)

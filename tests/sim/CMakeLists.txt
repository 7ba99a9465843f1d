morepucks_add_test(test_sim SOURCES test_epuck_model.cpp test_robot_models.cpp test_channel.cpp test_scenario.cpp
                   test_simulator.cpp test_group_diagnostics.cpp test_group_graph.cpp test_group_changes.cpp test_proximity.cpp
                   test_spatial_grid.cpp test_channel_reference.cpp test_safety_filter_run.cpp test_swarm_scale.cpp test_worker_pool.cpp
                   LIBS morepucks::controllers morepucks::sim LABELS sim)

morepucks_add_test(test_model SOURCES test_angles.cpp test_geometry.cpp test_curves.cpp test_geometry_set.cpp
                  test_json_reader.cpp test_snapshot_views.cpp LABELS model)

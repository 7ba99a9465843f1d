morepucks_add_test(test_controllers SOURCES test_conformance.cpp test_consensus.cpp LIBS morepucks::controllers morepucks::sim
                   LABELS controllers)

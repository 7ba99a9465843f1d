morepucks_add_test(test_study SOURCES test_study.cpp LIBS morepucks::study morepucks::controllers LABELS study)

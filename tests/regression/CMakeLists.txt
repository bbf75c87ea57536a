qdstar_add_test(test_regression SOURCES test_exact_solutions.cpp test_tillotson_tube.cpp LIBS qdstar::sim LABELS regression)
qdstar_add_test(test_bodies SOURCES test_bodies.cpp LIBS qdstar::engine LABELS regression)
qdstar_add_test(test_time_bins_regression SOURCES test_time_bins.cpp LIBS qdstar::sim LABELS regression)

qdstar_add_test(test_exact SOURCES test_exact.cpp LIBS qdstar::analysis LABELS unit)
qdstar_add_test(test_remnant SOURCES test_remnant.cpp LIBS qdstar::analysis LABELS unit)
qdstar_add_test(test_qdstar_search SOURCES test_qdstar_search.cpp LIBS qdstar::analysis LABELS unit)
qdstar_add_test(test_scaling SOURCES test_scaling.cpp LIBS qdstar::analysis LABELS unit)

qdstar_add_test(test_exact SOURCES test_exact.cpp LIBS qdstar::analysis LABELS unit)

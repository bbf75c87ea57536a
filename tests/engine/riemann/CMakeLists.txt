qdstar_add_test(test_riemann SOURCES test_riemann.cpp LIBS qdstar::riemann LABELS unit)

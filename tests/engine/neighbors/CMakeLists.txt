qdstar_add_test(test_kdtree SOURCES test_kdtree.cpp LIBS qdstar::neighbors LABELS unit)

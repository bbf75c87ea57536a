qdstar_add_test(test_checkpoint SOURCES test_checkpoint.cpp LIBS qdstar::engine LABELS unit)

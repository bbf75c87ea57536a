qdstar_add_test(test_gravity SOURCES test_gravity.cpp LIBS qdstar::gravity LABELS unit)

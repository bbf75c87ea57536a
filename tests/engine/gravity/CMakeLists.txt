qdstar_add_test(test_gravity SOURCES test_gravity.cpp LIBS qdstar::gravity LABELS unit)
qdstar_add_test(test_gravity_lists SOURCES test_gravity_lists.cpp LIBS qdstar::gravity LABELS unit)

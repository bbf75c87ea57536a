qdstar_add_test(test_checkpoint SOURCES test_checkpoint.cpp LIBS qdstar::engine LABELS unit)
qdstar_add_test(test_settle SOURCES test_settle.cpp LIBS qdstar::engine LABELS unit)
qdstar_add_test(test_gravity_phase SOURCES test_gravity_phase.cpp LIBS qdstar::engine LABELS unit)
qdstar_add_test(test_remnant_history SOURCES test_remnant_history.cpp LIBS qdstar::engine LABELS unit)

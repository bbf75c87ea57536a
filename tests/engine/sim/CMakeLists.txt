qdstar_add_test(test_checkpoint SOURCES test_checkpoint.cpp LIBS qdstar::engine LABELS unit)
qdstar_add_test(test_settle SOURCES test_settle.cpp LIBS qdstar::engine LABELS unit)
qdstar_add_test(test_particle_fields SOURCES test_particle_fields.cpp LIBS qdstar::engine LABELS unit)

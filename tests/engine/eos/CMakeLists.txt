qdstar_add_test(test_eos SOURCES test_eos.cpp test_hugoniot.cpp LIBS qdstar::eos LABELS unit)

qdstar_add_test(test_sph SOURCES test_kernel.cpp test_gsph.cpp LIBS qdstar::sim LABELS unit)

# Tests of common/: the pieces the server and the client share.
qdstar_add_test(test_common_term SOURCES test_term.cpp LIBS qdstar::options qdstar::term qdstar::cli LABELS unit)
qdstar_add_test(test_common_files SOURCES test_files.cpp LIBS qdstar::options qdstar::files LABELS unit)
if(TARGET qdstar_hdf5)
  qdstar_add_test(test_common_hdf5 SOURCES test_hdf5.cpp LIBS qdstar::options qdstar::hdf5 LABELS unit)
endif()
if(TARGET qdstar::results_json)
  qdstar_add_test(test_results_json SOURCES test_results_json.cpp LIBS qdstar::results_json LABELS unit)
endif()

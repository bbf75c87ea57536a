if(TARGET qdstar::results_json)
  qdstar_add_test(test_results_json SOURCES test_results_json.cpp LIBS qdstar::results_json LABELS unit)
endif()

# qdstar::results: the typed result of a run (plain structs, standard library only; the engine uses it).
# qdstar::results_json: its one JSON mapping (summary.json and the store), for the server and the client.
add_library(qdstar_results INTERFACE)
add_library(qdstar::results ALIAS qdstar_results)
target_include_directories(qdstar_results INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(qdstar_results INTERFACE qdstar::options)

find_package(nlohmann_json CONFIG QUIET)
if(nlohmann_json_FOUND)
  add_library(qdstar_results_json STATIC results_json.cpp)
  add_library(qdstar::results_json ALIAS qdstar_results_json)
  target_link_libraries(qdstar_results_json PUBLIC qdstar::results nlohmann_json::nlohmann_json
                        PRIVATE qdstar::warnings)
endif()

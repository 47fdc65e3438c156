add_executable(slung_bench slung_bench.cpp)
target_link_libraries(slung_bench PRIVATE slung::slung slung_io slung_campaign slung_flight benchmark::benchmark slung_warnings)
set_target_properties(slung_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

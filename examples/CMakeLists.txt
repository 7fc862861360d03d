add_executable(paper_example paper_example.cpp)
target_link_libraries(paper_example PRIVATE ffplan::verify)
target_compile_options(paper_example PRIVATE -Wall -Wextra -Wpedantic)
ffplan_sanitize(paper_example)

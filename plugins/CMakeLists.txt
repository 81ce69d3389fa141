add_subdirectory(util)

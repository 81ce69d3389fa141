add_executable(mspipe main.cpp)
target_link_libraries(mspipe PRIVATE mspipe_core)
target_compile_options(mspipe PRIVATE ${MSPIPE_WARNINGS})
install(TARGETS mspipe RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

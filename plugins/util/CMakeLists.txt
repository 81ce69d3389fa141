mspipe_add_plugin(util
  SOURCES plugin.cpp signal_source.cpp passthrough.cpp statistics.cpp write_csv.cpp)

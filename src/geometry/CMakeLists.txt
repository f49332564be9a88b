spoutdem_module(geometry SOURCES vessel.cpp DEPS spoutdem::config spoutdem::core)

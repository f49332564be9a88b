spoutdem_module(geometry SOURCES vessel.cpp DEPS spoutdem::core)

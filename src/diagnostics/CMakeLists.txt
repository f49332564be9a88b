spoutdem_module(diagnostics SOURCES psd.cpp DEPS spoutdem::particles spoutdem::core)

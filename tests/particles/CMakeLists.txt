spoutdem_test(test_particles SOURCES test_particles.cpp DEPS spoutdem::particles spoutdem::sim spoutdem::config LABELS unit)

spoutdem_test(test_particles SOURCES test_particles.cpp DEPS spoutdem::particles LABELS unit)

spoutdem_test(test_sim SOURCES test_bouncing_ball.cpp DEPS spoutdem::sim LABELS verification)

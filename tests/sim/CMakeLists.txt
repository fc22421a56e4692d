eddy_add_test(particles_test SOURCES particles_test.cc LIBS eddy_sim)

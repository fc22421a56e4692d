eddy_add_test(particles_test SOURCES particles_test.cc LIBS eddy_sim)
eddy_add_test(simulation_test SOURCES simulation_test.cc LIBS eddy_sim)
eddy_add_test(emitters_test SOURCES emitters_test.cc LIBS eddy_sim)
eddy_add_test(density_test SOURCES density_test.cc LIBS eddy_sim)

eddy_add_test(integrators_test SOURCES integrators_test.cc LIBS eddy_integrate absl::statusor)

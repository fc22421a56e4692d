# Service tests: an in-process eddyd on a real loopback channel.
eddy_add_test(fields_service_test SOURCES fields_service_test.cc LIBS eddy_service)
eddy_add_test(studies_service_test SOURCES studies_service_test.cc LIBS eddy_service)
eddy_add_test(sessions_service_test SOURCES sessions_service_test.cc LIBS eddy_service)

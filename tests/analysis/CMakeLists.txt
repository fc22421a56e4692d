eddy_add_test(study_test SOURCES study_test.cc LIBS eddy_analysis)
eddy_add_test(diagnostics_test SOURCES diagnostics_test.cc LIBS eddy_analysis)
eddy_add_test(lic_test SOURCES lic_test.cc LIBS eddy_analysis)
eddy_add_test(field_study_test SOURCES field_study_test.cc LIBS eddy_analysis)

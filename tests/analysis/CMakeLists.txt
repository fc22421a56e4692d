eddy_add_test(study_test SOURCES study_test.cc LIBS eddy_analysis)

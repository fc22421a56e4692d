eddy_add_test(checkpoint_test SOURCES checkpoint_test.cc LIBS eddy_store PkgConfig::XXHASH)

cms_add_test(io_h5_util_test h5_util_test.cc LIBS cms_io)

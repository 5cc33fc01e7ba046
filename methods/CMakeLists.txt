rfb_library(rfb_motion DIRS motion DEPS rfb_util Eigen3::Eigen PkgConfig::LIBZIP)

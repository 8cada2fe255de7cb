find_package(nanoflann REQUIRED)
holefill_module(align SOURCES align.cpp DEPS holefill::scan holefill::core Eigen3::Eigen nanoflann::nanoflann
  TBB::tbb fmt::fmt)

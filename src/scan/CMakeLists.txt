holefill_module(scan SOURCES transform.cpp conf.cpp range_scan.cpp triangulate.cpp load.cpp
  simulate.cpp DEPS holefill::core holefill::io TBB::tbb fmt::fmt)

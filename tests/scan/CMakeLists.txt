holefill_test(scan_transform_test SOURCES transform_test.cpp DEPS holefill::scan)
holefill_test(scan_conf_test SOURCES conf_test.cpp DEPS holefill::scan)
holefill_test(scan_range_scan_test SOURCES range_scan_test.cpp DEPS holefill::scan holefill::io
  DATA ScanReadRangeScan.ReadsTheBunnyScanGridAndPoints)
holefill_test(scan_triangulate_test SOURCES triangulate_test.cpp DEPS holefill::scan)
holefill_test(scan_real_data_test SOURCES real_data_test.cpp DEPS holefill::scan DATA ScanBunny.* ScanDragon.*)
holefill_test(scan_simulate_test SOURCES simulate_test.cpp DEPS holefill::scan)

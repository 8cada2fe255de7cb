if(TARGET holefill_merge)
  holefill_test(merge_test SOURCES merge_test.cpp DEPS holefill::merge)
  holefill_test(merge_bunny_test SOURCES merge_bunny_test.cpp DEPS holefill::merge DATA MergeBunny.*)
endif()

if(TARGET holefill_pipeline)
  holefill_test(pipeline_synthetic_test SOURCES pipeline_synthetic_test.cpp
    DEPS holefill::pipeline holefill::shapes holefill::scan)
  holefill_test(pipeline_turntable_caps_test SOURCES turntable_caps_test.cpp
    DEPS holefill::pipeline holefill::shapes holefill::scan)
  holefill_test(pipeline_caps_volume_test SOURCES caps_volume_test.cpp
    DEPS holefill::pipeline holefill::shapes holefill::scan holefill::extract
    DATA PipelineCapsVolume.KeptVolumeOfTheBunnyIsOnePieceOfGenusZero
         PipelineCapsVolume.AFineBunnysKeptVolumeHasNoHandleTheMeshHasNot)
  holefill_test(pipeline_bunny_test SOURCES pipeline_bunny_test.cpp
    DEPS holefill::pipeline nlohmann_json::nlohmann_json
    DATA PipelineBunny.DefaultTopologyMatchesTheBaseline PipelineBunny.DefaultFidelityIsWithinTheBaseline
         PipelineBunny.VripIsClosedButHasLargerGenusAndInventsFarMore)
  target_compile_definitions(pipeline_bunny_test PRIVATE
    HOLEFILL_BUNNY_BASELINE="${CMAKE_CURRENT_SOURCE_DIR}/bunny_baseline.json")
  holefill_test(pipeline_errors_test SOURCES pipeline_errors_test.cpp
    DEPS holefill::pipeline holefill::shapes holefill::scan)
  holefill_test(pipeline_vri_bunny_test SOURCES vri_bunny_test.cpp
    DEPS holefill::pipeline holefill::merge holefill::scan DATA VriBunny.*)
endif()

# End-to-end tests of the holefill command line: each test runs the real
# binary (${HOLEFILL_BINARY_DIR}/holefill) in a fresh temporary folder and
# reads what it wrote back with the library. Labelled cli, and data where
# they read the bundled scans (tests/CMakeLists.txt). The tests of the
# commands that need an optional part are compiled only where the binary
# has it (HOLEFILL_WITH_VDB, HOLEFILL_WITH_VIEWER: 1 or 0).
function(holefill_cli_test name)
  holefill_test(${name} ${ARGN} LABEL cli)
  add_dependencies(${name} holefill)
  target_compile_definitions(${name} PRIVATE HOLEFILL_WITH_VDB=$<BOOL:${HOLEFILL_WITH_VDB}>
    HOLEFILL_WITH_VIEWER=$<BOOL:${HOLEFILL_WITH_VIEWER}>)
endfunction()

holefill_cli_test(cli_test SOURCES cli_test.cpp
  DEPS holefill::core holefill::io holefill::mesh holefill::scan holefill::volume nlohmann_json::nlohmann_json
  DATA CliUsage.MissingRequiredOutputExitsOneAndWritesNothing CliUsage.UnknownOptionExitsOne
       CliInputErrors.OutputIsNeverAFifoAndLinksAreFollowed CliVolumeErrors.ForeignFileExitsTwoWithBadMagic
       CliConfErrors.MalformedBmeshLineExitsTwoNamingTheLine CliOutputErrors.MissingOutputFolderExitsThree
       CliOutputErrors.OutputFolderThatIsAFileExitsThree CliBadOptions.VoxelWithUnknownUnitExitsTwoNamingTheOption
       CliBadOptions.RampOutOfRangeExitsTwoNamingTheOption CliBadOptions.DeepBackNotALengthExitsTwoNamingTheOption
       CliBadOptions.BoundsNotSixNumbersExitsTwoNamingTheOption
       CliBadOptions.RenderSizeOutOfRangeExitsTwoNamingTheOption
       CliBadOptions.RenderElevationOutOfRangeExitsTwoNamingTheOption
       CliBadOptions.UnknownMeshExtensionExitsTwoNamingTheOutput
       CliBadOptions.ScanViewsOutOfRangeExitsTwoNamingTheOption
       CliBadOptions.ReconstructUnknownFillExitsTwoNamingTheOption
       CliBadOptions.ReconstructUnknownOperatorExitsTwoNamingTheOption
       CliBadOptions.ReconstructNegativeVoxelExitsTwoNamingTheOption Cli.MergeWithBoundsUsesTheGivenBox
       CliMesh.StatsJsonOnBunnyHasTheDocumentedKeysAndValues CliMesh.StatsTableOnBunnyShowsFacesAndGenus
       CliMesh.StatsGivesTheSameReportForEveryMeshFormat CliMesh.FillFanAndExtractWriteEveryMeshFormat
       CliMesh.FillFanClosesTheBunny CliMesh.FillFanWritesObjByExtension CliMesh.RenderWritesPngOfTheRequestedSize
       CliMesh.RenderDefaultsTo800By800 CliVolume.ExportVdbThenImportVdbGivesTheSameVolume
       CliScans.ScanSimNotesAnOpenMesh CliReconstruct.* CliProgress.QuietLeavesStderrEmpty
       CliHandles.ReconstructPrintsTheHandleSummaryAndJson CliAlign.* CliHoles.NoDataCapMakesAHoleThatTheDefaultCloses
       CliHoles.ReconstructWithinBoundsStaysInTheBox
       CliResources.MergeOverTheMemoryLimitExitsSixWithTheEstimateAndTheFlag
       CliResources.ATinyVoxelIsRefusedAtOnceNotAfterMinutes CliResources.ScansFarApartAreRefusedByTheEstimate
       CliRanges.EveryRangeTheHelpGivesIsEnforced CliReconstructView.ServesTheRepairedVolumeAndStopsCleanlyOnCtrlC)
holefill_cli_test(cli_memory_test SOURCES memory_test.cpp
  DEPS holefill::core holefill::io holefill::volume nlohmann_json::nlohmann_json
  DATA CliMemory.EveryCommandRefusesASizeThatIsNotOne)
# Issue 23's hardening: open meshes for handles, messages in the user's
# words, jitter's ranges, distinct outputs.
holefill_cli_test(cli_misc_hardening_test SOURCES misc_hardening_test.cpp
  DEPS holefill::core holefill::io holefill::mesh holefill::scan holefill::volume nlohmann_json::nlohmann_json
  DATA CliMessages.MergeWithATinyVoxelNamesTheVoxelFlagNotTheDeepBackCount
       CliJitter.ATranslationOutOfRangeIsRefusedNamingTheFlag CliJitter.ALargeButSaneJitterWritesFinitePoses
       CliDistinctOutputs.ReconstructRefusesAPictureThatIsItsMeshBeforeTheWork)
# The optional parts as the command line shows them: --help, and the
# refusals of a build without them.
holefill_cli_test(cli_features_test SOURCES features_test.cpp DEPS holefill::core holefill::io holefill::volume
  nlohmann_json::nlohmann_json)

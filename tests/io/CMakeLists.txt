holefill_test(io_ply_test SOURCES ply_test.cpp DEPS holefill::io
  DATA IoPlyRead.ReadsStanfordRangeScanBun000 IoPlyRead.ReadsStanfordDragonScanWithByeLines
       IoPlyRead.ReadsZipperedBunnyWithExtraVertexProperties IoPlyRead.HoldsEachPropertyAtItsDeclaredSize)
holefill_test(io_ply_errors_test SOURCES ply_errors_test.cpp DEPS holefill::io)
holefill_test(io_mesh_test SOURCES mesh_io_test.cpp DEPS holefill::io
  DATA IoMesh.ReadsZipperedBunny IoMesh.RangeScanReadsAsPointSet IoMesh.ZipperedBunnyRoundTripsThroughBinaryPly)
holefill_test(io_mesh_formats_test SOURCES mesh_formats_test.cpp DEPS holefill::io holefill::mesh
  DATA IoMeshFormats.BunnyKeepsItsTopologyThroughEveryFormat)

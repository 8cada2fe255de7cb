// VTK's vtkFlyingEdges3D on the same field as bench_marching_cubes, for the
// speed comparison (normals, gradients and scalars off: marching_cubes
// computes none of them).
#include <benchmark/benchmark.h>

#include <vtkFloatArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkSMPTools.h>

#include <thread>

#include "bench_util.h"
#include "mesh/bench_field.h"

namespace {

void BM_VtkFlyingEdges(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  vtkSMPTools::Initialize(threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency()));
  // VTK only reads the array; it is not freed by VTK (save = 1).
  auto& values = const_cast<std::vector<float>&>(holefill::bench::bumpy_sphere_field(n));
  vtkNew<vtkFloatArray> scalars;
  scalars->SetArray(values.data(), static_cast<vtkIdType>(values.size()), 1);
  vtkNew<vtkImageData> image;
  image->SetDimensions(n, n, n);
  image->GetPointData()->SetScalars(scalars);
  vtkNew<vtkFlyingEdges3D> fe;
  fe->SetInputData(image);
  fe->SetValue(0, 0.0);
  fe->ComputeNormalsOff();
  fe->ComputeGradientsOff();
  fe->ComputeScalarsOff();
  vtkIdType triangles = 0;
  for (auto _ : state) {
    fe->Modified();
    fe->Update();
    triangles = fe->GetOutput()->GetNumberOfPolys();
  }
  holefill::bench::report_contouring(state, static_cast<double>(triangles), static_cast<double>(n) * n * n);
}

BENCHMARK(BM_VtkFlyingEdges)
    ->ArgNames({"n", "threads"})
    ->Args({256, 1})
    ->Args({256, 0})
    ->Args({512, 1})
    ->Args({512, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

#include "postprocess/post/render.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCutter.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkLookupTable.h>
#include <vtkPNGWriter.h>
#include <vtkPlane.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkStreamTracer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnstructuredGrid.h>
#include <vtkWindowToImageFilter.h>

#include "pipeline/errors.hpp"

// The OpenGL back end registers itself through VTK's object factories; nothing in the
// build runs vtk_module_autoinit, so the modules that rendering needs are initialised here.
#include <vtkAutoInit.h>
VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkRenderingFreeType);
VTK_MODULE_INIT(vtkInteractionStyle);

namespace pulmo::post {

template <class T>
using Ptr = vtkSmartPointer<T>;

struct ImageRenderer::Impl {
  Ptr<vtkRenderWindow> window = Ptr<vtkRenderWindow>::New();
  Ptr<vtkRenderer> renderer = Ptr<vtkRenderer>::New();
};

ImageRenderer::ImageRenderer(int width, int height) : impl_(std::make_unique<Impl>()) {
  impl_->window->SetOffScreenRendering(1);
  impl_->window->SetSize(width, height);
  impl_->window->AddRenderer(impl_->renderer);
  impl_->renderer->SetBackground(1, 1, 1);
}

ImageRenderer::~ImageRenderer() = default;

namespace {

// Magnitude of a vector array as its own scalar array (so mappers colour by it).
vtkDataArray* scalar_for(vtkDataSet* data, const std::string& field) {
  vtkDataArray* a = data->GetPointData()->GetArray(field.c_str());
  require_internal(a != nullptr, "render: no point array " + field);
  if (a->GetNumberOfComponents() == 1) return a;
  const std::string name = field + "_magnitude";
  if (vtkDataArray* m = data->GetPointData()->GetArray(name.c_str())) return m;
  auto m = Ptr<vtkDoubleArray>::New();
  m->SetName(name.c_str());
  m->SetNumberOfTuples(a->GetNumberOfTuples());
  for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i) {
    double s = 0;
    for (int c = 0; c < a->GetNumberOfComponents(); ++c) s += std::pow(a->GetComponent(i, c), 2);
    m->SetValue(i, std::sqrt(s));
  }
  data->GetPointData()->AddArray(m);
  return m;
}

Ptr<vtkLookupTable> rainbow(double lo, double hi) {
  auto lut = Ptr<vtkLookupTable>::New();
  lut->SetHueRange(0.667, 0.0);
  lut->SetTableRange(lo, hi < lo ? lo : (hi == lo ? lo + 1e-12 : hi));
  lut->Build();
  return lut;
}

Ptr<vtkActor> coloured(vtkPolyData* data, const std::string& field, vtkLookupTable* lut) {
  auto mapper = Ptr<vtkPolyDataMapper>::New();
  mapper->SetInputData(data);
  mapper->SetScalarModeToUsePointFieldData();
  mapper->SelectColorArray(field.c_str());
  mapper->SetLookupTable(lut);
  mapper->SetUseLookupTableScalarRange(true);
  mapper->ScalarVisibilityOn();
  auto actor = Ptr<vtkActor>::New();
  actor->SetMapper(mapper);
  return actor;
}

Ptr<vtkActor> plain(vtkPolyData* data, double r, double g, double b, double opacity) {
  auto mapper = Ptr<vtkPolyDataMapper>::New();
  mapper->SetInputData(data);
  mapper->ScalarVisibilityOff();
  auto actor = Ptr<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(r, g, b);
  actor->GetProperty()->SetOpacity(opacity);
  return actor;
}

Ptr<vtkScalarBarActor> bar(vtkLookupTable* lut, const std::string& label) {
  auto b = Ptr<vtkScalarBarActor>::New();
  b->SetLookupTable(lut);
  b->SetTitle(label.c_str());
  b->SetNumberOfLabels(5);
  b->SetWidth(0.1);
  b->SetHeight(0.7);
  b->SetPosition(0.88, 0.15);
  b->GetTitleTextProperty()->SetColor(0, 0, 0);
  b->GetLabelTextProperty()->SetColor(0, 0, 0);
  b->GetTitleTextProperty()->SetFontSize(12);
  b->SetLabelFormat("%.3g");
  return b;
}

void snapshot(vtkRenderWindow* window, vtkRenderer* renderer, const View& view, const std::string& title,
              const std::string& png) {
  auto text = Ptr<vtkTextActor>::New();
  text->SetInput(title.c_str());
  text->GetTextProperty()->SetColor(0, 0, 0);
  text->GetTextProperty()->SetFontSize(16);
  text->SetDisplayPosition(10, 10);
  renderer->AddActor2D(text);
  vtkCamera* cam = renderer->GetActiveCamera();
  cam->SetFocalPoint(view.focal.data());
  cam->SetPosition(view.focal[0] + view.distance * view.normal[0], view.focal[1] + view.distance * view.normal[1],
                   view.focal[2] + view.distance * view.normal[2]);
  cam->SetViewUp(view.up.data());
  renderer->ResetCamera();  // keeps the direction, fits what is drawn
  cam->Zoom(1.15);
  renderer->ResetCameraClippingRange();
  window->Render();
  auto grab = Ptr<vtkWindowToImageFilter>::New();
  grab->SetInput(window);
  grab->ReadFrontBufferOff();
  grab->Update();
  auto writer = Ptr<vtkPNGWriter>::New();
  writer->SetFileName(png.c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  require_internal(std::filesystem::exists(png), "render: VTK wrote no image " + png);
  renderer->RemoveAllViewProps();
}

}  // namespace

void ImageRenderer::slice(vtkUnstructuredGrid* grid, vtkPolyData* wall, const Vec3& origin, const Vec3& normal,
                          const std::string& field, const std::string& label, int seeds, const Vec3& seed_origin,
                          const Vec3& seed_normal,
                          double seed_radius, const View& view, const std::string& title, const std::string& png) {
  vtkDataArray* s = scalar_for(grid, field);
  auto plane = Ptr<vtkPlane>::New();
  plane->SetOrigin(origin[0], origin[1], origin[2]);
  plane->SetNormal(normal[0], normal[1], normal[2]);
  auto cut = Ptr<vtkCutter>::New();
  cut->SetInputData(grid);
  cut->SetCutFunction(plane);
  cut->Update();
  double range[2];
  s->GetRange(range);
  auto lut = rainbow(range[0], range[1]);
  vtkRenderer* r = impl_->renderer;
  r->AddActor(coloured(cut->GetOutput(), s->GetName(), lut));
  r->AddActor(plain(wall, 0.7, 0.7, 0.7, 0.15));
  if (seeds > 0) {
    // Seeds on a polar grid over the disc.
    auto pts = Ptr<vtkPoints>::New();
    const Vec3 e1 = std::abs(seed_normal[0]) > 0.9 ? Vec3::UnitY() : Vec3::UnitX();
    const Vec3 a = seed_normal.cross(e1).normalized();
    const Vec3 b = seed_normal.cross(a);
    const int rings = std::max(1, static_cast<int>(std::sqrt(seeds / 3.0)));
    for (int i = 1; i <= rings; ++i) {
      const double rr = seed_radius * i / (rings + 0.5);
      const int m = std::max(1, seeds * (2 * i - 1) / (rings * rings));
      for (int k = 0; k < m; ++k) {
        const double ph = 2 * M_PI * k / m;
        pts->InsertNextPoint(seed_origin[0] + rr * (std::cos(ph) * a[0] + std::sin(ph) * b[0]),
                             seed_origin[1] + rr * (std::cos(ph) * a[1] + std::sin(ph) * b[1]),
                             seed_origin[2] + rr * (std::cos(ph) * a[2] + std::sin(ph) * b[2]));
      }
    }
    auto seed = Ptr<vtkPolyData>::New();
    seed->SetPoints(pts);
    auto tracer = Ptr<vtkStreamTracer>::New();
    tracer->SetInputData(grid);
    tracer->SetSourceData(seed);
    tracer->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "velocity");
    tracer->SetIntegratorTypeToRungeKutta45();
    tracer->SetIntegrationDirectionToBoth();
    double bounds[6];
    grid->GetBounds(bounds);
    tracer->SetMaximumPropagation(2 * std::sqrt(std::pow(bounds[1] - bounds[0], 2) + std::pow(bounds[3] - bounds[2], 2) +
                                                std::pow(bounds[5] - bounds[4], 2)));
    tracer->SetMaximumNumberOfSteps(3000);
    tracer->Update();
    auto lines = Ptr<vtkPolyData>::New();
    lines->ShallowCopy(tracer->GetOutput());
    if (lines->GetNumberOfPoints() > 0 && lines->GetPointData()->GetArray(s->GetName())) {
      auto actor = coloured(lines, s->GetName(), lut);
      actor->GetProperty()->SetLineWidth(1.5);
      r->AddActor(actor);
    }
  }
  r->AddActor2D(bar(lut, label));
  snapshot(impl_->window, r, view, title, png);
}

void ImageRenderer::surface(vtkPolyData* surf, const std::string& field, const std::string& label, const View& view,
                            const std::string& title, const std::string& png) {
  vtkDataArray* s = scalar_for(surf, field);
  double range[2];
  s->GetRange(range);
  auto lut = rainbow(range[0], range[1]);
  impl_->renderer->AddActor(coloured(surf, s->GetName(), lut));
  impl_->renderer->AddActor2D(bar(lut, label));
  snapshot(impl_->window, impl_->renderer, view, title, png);
}

void ImageRenderer::isosurface(vtkPolyData* iso, vtkPolyData* wall, vtkPolyData* valve, const std::string& field,
                               const std::string& label, const View& view, const std::string& title,
                               const std::string& png) {
  vtkRenderer* r = impl_->renderer;
  if (iso->GetNumberOfPoints() > 0) {
    vtkDataArray* s = scalar_for(iso, field);
    double range[2];
    s->GetRange(range);
    auto lut = rainbow(range[0], range[1]);
    r->AddActor(coloured(iso, s->GetName(), lut));
    r->AddActor2D(bar(lut, label));
  }
  r->AddActor(plain(wall, 0.7, 0.7, 0.7, 0.15));
  if (valve) r->AddActor(plain(valve, 0.9, 0.75, 0.2, 1.0));
  snapshot(impl_->window, r, view, title, png);
}

}  // namespace pulmo::post

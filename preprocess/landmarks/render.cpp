#include "preprocess/landmarks/render.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include <fmt/format.h>
#include <vtkActor.h>
#include <vtkBillboardTextActor3D.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCoordinate.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkGlyph3D.h>
#include <vtkIdList.h>
#include <vtkIntArray.h>
#include <vtkPNGWriter.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSphereSource.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkTubeFilter.h>
#include <vtkWindowToImageFilter.h>
#include <vtkXMLPolyDataReader.h>

#include "pipeline/atomic_file.hpp"
#include "pipeline/units.hpp"
#include "pipeline/vtk_io.hpp"

#include <vtkAutoInit.h>
VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkRenderingFreeType);
VTK_MODULE_INIT(vtkInteractionStyle);

extern char** environ;

namespace pulmo::landmarks {

template <class T>
using Ptr = vtkSmartPointer<T>;

namespace {
enum Kind { centreline = 0, ring = 1, commissure_loop = 2, axis = 3, stent = 4, commissure = 5, centre = 6 };

void add_field(vtkPolyData* p, const char* name, const Vec3& v) {
  auto a = Ptr<vtkDoubleArray>::New();
  a->SetName(name);
  a->SetNumberOfComponents(3);
  a->InsertNextTuple(v.data());
  p->GetFieldData()->AddArray(a);
}
Vec3 field3(vtkPolyData* p, const char* name) {
  Vec3 v = Vec3::Zero();
  if (auto* a = p->GetFieldData()->GetArray(name))
    for (int c = 0; c < 3; ++c) v[c] = a->GetComponent(0, c);
  return v;
}
}  // namespace

vtkSmartPointer<vtkPolyData> scene_of(const Result& r) {
  auto pts = Ptr<vtkPoints>::New();
  auto lines = Ptr<vtkCellArray>::New();
  auto verts = Ptr<vtkCellArray>::New();
  auto kind_lines = std::vector<int>(), kind_verts = std::vector<int>();
  auto polyline = [&](const std::vector<Vec3>& p, bool closed, int kind) {
    if (p.size() < 2) return;
    std::vector<vtkIdType> ids;
    for (const auto& x : p) ids.push_back(pts->InsertNextPoint(x.data()));
    if (closed) ids.push_back(ids.front());
    lines->InsertNextCell(vtkIdType(ids.size()), ids.data());
    kind_lines.push_back(kind);
  };
  auto vertex = [&](const Vec3& x, int kind) {
    const vtkIdType id = pts->InsertNextPoint(x.data());
    verts->InsertNextCell(1, &id);
    kind_verts.push_back(kind);
  };
  std::vector<Vec3> line;
  for (size_t i = 0; i < r.centreline.size() && i < r.profile.size(); ++i)
    if (r.profile[i].s <= r.s_ring + 1.5 * r.ring_diameter) line.push_back(r.centreline[i]);
  polyline(line, false, centreline);
  polyline(r.ring_loop, true, ring);
  polyline(r.commissure_loop, true, commissure_loop);
  polyline({r.ring_point - 0.8 * r.ring_diameter * r.ring_normal, r.ring_point + 0.8 * r.ring_diameter * r.ring_normal},
           false, axis);
  for (const auto& p : r.stent_vertices) vertex(p, stent);
  for (const auto& p : r.commissures) vertex(p, commissure);
  vertex(r.ring_point, centre);
  auto out = Ptr<vtkPolyData>::New();
  out->SetPoints(pts);
  out->SetVerts(verts);
  out->SetLines(lines);
  auto kinds = Ptr<vtkIntArray>::New();
  kinds->SetName("Kind");
  for (int k : kind_verts) kinds->InsertNextValue(k);  // VTK orders cells: vertices, then lines
  for (int k : kind_lines) kinds->InsertNextValue(k);
  out->GetCellData()->AddArray(kinds);
  add_field(out, "RingPoint", r.ring_point);
  add_field(out, "RingNormal", r.ring_normal);
  add_field(out, "Reference", r.reference);
  add_field(out, "RingDiameter", Vec3(r.ring_diameter, 0, 0));
  set_length_unit(out, "m");
  return out;
}

namespace {

// The cells of one kind, with their own points only (a glyph filter draws every point).
Ptr<vtkPolyData> of_kind(vtkPolyData* scene, int kind) {
  auto out = Ptr<vtkPolyData>::New();
  auto pts = Ptr<vtkPoints>::New();
  auto lines = Ptr<vtkCellArray>::New(), verts = Ptr<vtkCellArray>::New();
  vtkDataArray* kinds = scene->GetCellData()->GetArray("Kind");
  auto ids = Ptr<vtkIdList>::New();
  for (vtkIdType c = 0; kinds && c < scene->GetNumberOfCells(); ++c) {
    if (int(kinds->GetTuple1(c)) != kind) continue;
    scene->GetCellPoints(c, ids);
    std::vector<vtkIdType> mine;
    for (vtkIdType k = 0; k < ids->GetNumberOfIds(); ++k) mine.push_back(pts->InsertNextPoint(scene->GetPoint(ids->GetId(k))));
    (mine.size() == 1 ? verts : lines)->InsertNextCell(vtkIdType(mine.size()), mine.data());
  }
  out->SetPoints(pts);
  out->SetLines(lines);
  out->SetVerts(verts);
  return out;
}

Ptr<vtkActor> actor_of(vtkAlgorithmOutput* port, vtkPolyData* data, double r, double g, double b, double opacity) {
  auto mapper = Ptr<vtkPolyDataMapper>::New();
  if (port)
    mapper->SetInputConnection(port);
  else
    mapper->SetInputData(data);
  mapper->ScalarVisibilityOff();
  auto actor = Ptr<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(r, g, b);
  actor->GetProperty()->SetOpacity(opacity);
  return actor;
}

void add_scene(vtkRenderer* ren, vtkPolyData* artery, vtkPolyData* scene, double size) {
  ren->AddActor(actor_of(nullptr, artery, 0.85, 0.45, 0.40, 0.25));
  const struct {
    int kind;
    double radius, r, g, b;
  } tubes[] = {{centreline, 0.012, 0.1, 0.1, 0.1}, {ring, 0.02, 0.0, 0.65, 0.0},
               {commissure_loop, 0.012, 0.2, 0.3, 0.9}, {axis, 0.012, 0.0, 0.45, 0.0}};
  for (const auto& t : tubes) {
    auto data = of_kind(scene, t.kind);
    if (data->GetNumberOfLines() == 0) continue;
    auto tube = Ptr<vtkTubeFilter>::New();
    tube->SetInputData(data);
    tube->SetRadius(t.radius * size);
    tube->SetNumberOfSides(12);
    ren->AddActor(actor_of(tube->GetOutputPort(), nullptr, t.r, t.g, t.b, 1.0));
  }
  const struct {
    int kind;
    double radius, r, g, b;
  } balls[] = {{stent, 0.04, 0.85, 0.1, 0.1}, {commissure, 0.055, 0.15, 0.25, 0.95}, {centre, 0.04, 0.0, 0.6, 0.0}};
  for (const auto& s : balls) {
    auto data = of_kind(scene, s.kind);
    auto sphere = Ptr<vtkSphereSource>::New();
    sphere->SetRadius(s.radius * size);
    sphere->SetThetaResolution(16);
    sphere->SetPhiResolution(16);
    auto glyph = Ptr<vtkGlyph3D>::New();
    glyph->SetInputData(data);
    glyph->SetSourceConnection(sphere->GetOutputPort());
    glyph->ScalingOff();
    ren->AddActor(actor_of(glyph->GetOutputPort(), nullptr, s.r, s.g, s.b, 1.0));
    // Numbers beside the stent vertices and commissures (the order pulmo-valve-place relies on).
    if (s.kind == centre) continue;
    for (vtkIdType i = 0; i < data->GetNumberOfPoints(); ++i) {
      auto label = Ptr<vtkBillboardTextActor3D>::New();
      label->SetInput(fmt::format("{}{}", s.kind == stent ? "S" : "C", i).c_str());
      label->SetPosition(data->GetPoint(i));
      label->SetDisplayOffset(s.kind == stent ? 8 : -28, s.kind == stent ? 8 : -20);
      label->GetTextProperty()->SetColor(s.r, s.g, s.b);
      label->GetTextProperty()->SetFontSize(16);
      label->GetTextProperty()->BoldOn();
      ren->AddActor(label);
    }
  }
}

void title(vtkRenderer* ren, const std::string& text) {
  auto t = Ptr<vtkTextActor>::New();
  t->SetInput(text.c_str());
  t->GetTextProperty()->SetColor(0, 0, 0);
  t->GetTextProperty()->SetFontSize(16);
  t->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  t->SetPosition(0.02, 0.02);
  ren->AddActor2D(t);
}

}  // namespace

int render_png_main(int argc, char** argv) {
  if (argc < 8) return 2;
  try {
    silence_vtk_output();
    auto artery = read_surface(argv[2]);
    scale_to_metres(artery, std::atof(argv[3]));
    auto reader = Ptr<vtkXMLPolyDataReader>::New();
    reader->SetFileName(argv[4]);
    reader->Update();
    vtkPolyData* scene = reader->GetOutput();
    if (scene->GetNumberOfPoints() == 0) throw std::runtime_error(std::string("empty scene ") + argv[4]);
    const std::string png = argv[5];
    const int width = std::atoi(argv[6]), height = std::atoi(argv[7]);
    const Vec3 p = field3(scene, "RingPoint"), n = field3(scene, "RingNormal").normalized();
    const Vec3 ref = field3(scene, "Reference").normalized();
    const double d = field3(scene, "RingDiameter").x();
    const Vec3 side = n.cross(ref).normalized();

    auto window = Ptr<vtkRenderWindow>::New();
    window->SetOffScreenRendering(1);
    window->SetSize(width, height);
    window->SetMultiSamples(0);
    struct View {
      double x0, x1;
      Vec3 eye, up;
      double half;  // half the extent to frame, in ring diameters
      std::string title;
    } views[] = {{0.0, 0.5, n, ref, 0.75, "along the axis, from downstream (up: towards the largest outlet)"},
                 {0.5, 1.0, side, n, 1.1, "across the axis (up: downstream)"}};
    for (const auto& v : views) {
      auto ren = Ptr<vtkRenderer>::New();
      ren->SetViewport(v.x0, 0, v.x1, 1);
      ren->SetBackground(1, 1, 1);
      ren->SetUseDepthPeeling(1);
      ren->SetMaximumNumberOfPeels(8);
      add_scene(ren, artery, scene, d);
      title(ren, v.title);
      window->AddRenderer(ren);
      vtkCamera* cam = ren->GetActiveCamera();
      cam->SetFocalPoint(p.data());
      const Vec3 eye = p + 10 * d * v.eye;
      cam->SetPosition(eye.data());
      cam->SetViewUp(v.up.data());
      cam->SetViewAngle(30);
      // Frame a box of +-half ring diameters about the ring centre.
      const double h = v.half * d;
      double bounds[6] = {p.x() - h, p.x() + h, p.y() - h, p.y() + h, p.z() - h, p.z() + h};
      ren->ResetCamera(bounds);
      ren->ResetCameraClippingRange();
    }
    window->SetAlphaBitPlanes(1);
    window->Render();
    auto grab = Ptr<vtkWindowToImageFilter>::New();
    grab->SetInput(window);
    grab->ReadFrontBufferOff();
    grab->Update();
    auto writer = Ptr<vtkPNGWriter>::New();
    writer->SetFileName(png.c_str());
    writer->SetInputConnection(grab->GetOutputPort());
    writer->Write();
    return std::filesystem::exists(png) && std::filesystem::file_size(png) > 0 ? 0 : 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "render: %s\n", e.what());
    return 2;
  }
}

std::string render_png(const Result& r, const std::string& artery, double metres_per_unit,
                       const std::string& png_temp, int width, int height) {
  const char* display = std::getenv("DISPLAY");
  const bool have_display = display && *display;
  const bool have_xvfb = std::system("command -v xvfb-run > /dev/null 2>&1") == 0;
  if (!have_display && !have_xvfb)
    return "no DISPLAY and no xvfb-run (install the Debian package 'xvfb')";
  char self[4096];
  const ssize_t len = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (len <= 0) return "cannot find this executable (/proc/self/exe)";
  self[len] = 0;
  AtomicFile scene_file(png_temp + ".scene.vtp");
  write_vtk_xml(scene_of(r), scene_file.temp_path());
  std::vector<std::string> args;
  if (!have_display) args = {"xvfb-run", "-a", "-s", fmt::format("-screen 0 {}x{}x24", width, height)};
  for (const std::string& a : {std::string(self), std::string("--render-png"), artery,
                               fmt::format("{:.17g}", metres_per_unit), scene_file.temp_path(), png_temp,
                               std::to_string(width), std::to_string(height)})
    args.push_back(a);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return "cannot start " + args[0];
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return "lost the rendering process";
  if (WIFSIGNALED(status)) return fmt::format("the rendering process died (signal {})", WTERMSIG(status));
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return fmt::format("the rendering process failed (exit {}){}", WIFEXITED(status) ? WEXITSTATUS(status) : -1,
                       have_display ? "" : " under xvfb-run");
  if (!std::filesystem::exists(png_temp)) return "the rendering process wrote no image";
  return "";
}

}  // namespace pulmo::landmarks

#include "gui/skeleton_renderer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <numbers>
#include <string>

#include "core/kinematics/forward_kinematics.h"
#include "gui/figure_meshes.h"
#include "gui/osmesa_context.h"

namespace pb::gui {

Result<View> ParseView(std::string_view name) {
  if (name == "front") return View::kFront;
  if (name == "side") return View::kSide;
  if (name == "top") return View::kTop;
  return Fail(ErrorCode::kInvalidArgument,
              "unknown view '" + std::string(name) + "' (front, side or top)");
}

std::string_view ViewName(View view) {
  switch (view) {
    case View::kFront:
      return "front";
    case View::kSide:
      return "side";
    case View::kTop:
      return "top";
  }
  return "front";
}

namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

int JointSide(std::string_view name) {
  const std::string n = Lower(name);
  const auto starts = [&n](std::string_view p) { return n.rfind(p, 0) == 0; };
  if (starts("l_") || starts("l.") || starts("left") || n.find("left") != std::string::npos) {
    return -1;
  }
  if (starts("r_") || starts("r.") || starts("right") || n.find("right") != std::string::npos) {
    return 1;
  }
  // Blender's and Mixamo's suffixes: "hand.L", "upperarm_l".
  if (n.size() > 2 && (n.ends_with(".l") || n.ends_with("_l"))) return -1;
  if (n.size() > 2 && (n.ends_with(".r") || n.ends_with("_r"))) return 1;
  return 0;
}

void SkeletonMesh::Add(const Eigen::Vector3d& position_m, const Eigen::Vector3d& normal,
                       const Colour& c) {
  const std::array<float, kFloatsPerVertex> v = {static_cast<float>(position_m.x()),
                                                 static_cast<float>(position_m.y()),
                                                 static_cast<float>(position_m.z()),
                                                 static_cast<float>(normal.x()),
                                                 static_cast<float>(normal.y()),
                                                 static_cast<float>(normal.z()),
                                                 c.r,
                                                 c.g,
                                                 c.b};
  vertices.insert(vertices.end(), v.begin(), v.end());
  lo_m = lo_m.cwiseMin(position_m);
  hi_m = hi_m.cwiseMax(position_m);
}

namespace {

constexpr int kCylinderSides = 14;
constexpr int kSphereRings = 10;
constexpr int kSphereSegments = 18;

void PushVertex(const Vec3& p, const Vec3& n, const Colour& c, SkeletonMesh* mesh) {
  mesh->Add(p, n, c);
}

// Any two unit vectors perpendicular to unit `axis` and to each other.
void Perpendiculars(const Vec3& axis, Vec3* u, Vec3* v) {
  const Vec3 other = std::abs(axis.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  *u = axis.cross(other).normalized();
  *v = axis.cross(*u);
}

void PushSphere(const Vec3& centre, double radius, const Colour& c, SkeletonMesh* mesh) {
  const auto point = [](int ring, int segment) {
    const double theta = std::numbers::pi * ring / kSphereRings;  // from +Y
    const double phi = 2.0 * std::numbers::pi * segment / kSphereSegments;
    return Vec3(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
  };
  for (int ring = 0; ring < kSphereRings; ++ring) {
    for (int s = 0; s < kSphereSegments; ++s) {
      const Vec3 a = point(ring, s), b = point(ring + 1, s), d = point(ring, s + 1),
                 e = point(ring + 1, s + 1);
      for (const Vec3& n : {a, b, e, a, e, d}) PushVertex(centre + radius * n, n, c, mesh);
    }
  }
}

void PushCylinder(const Vec3& from, const Vec3& to, double radius, const Colour& c,
                  SkeletonMesh* mesh) {
  const Vec3 axis = (to - from).normalized();
  Vec3 u, v;
  Perpendiculars(axis, &u, &v);
  for (int s = 0; s < kCylinderSides; ++s) {
    const double a0 = 2.0 * std::numbers::pi * s / kCylinderSides;
    const double a1 = 2.0 * std::numbers::pi * (s + 1) / kCylinderSides;
    const Vec3 n0 = std::cos(a0) * u + std::sin(a0) * v;
    const Vec3 n1 = std::cos(a1) * u + std::sin(a1) * v;
    PushVertex(from + radius * n0, n0, c, mesh);
    PushVertex(to + radius * n0, n0, c, mesh);
    PushVertex(to + radius * n1, n1, c, mesh);
    PushVertex(from + radius * n0, n0, c, mesh);
    PushVertex(to + radius * n1, n1, c, mesh);
    PushVertex(from + radius * n1, n1, c, mesh);
  }
}

// Corner i (0..7) of the box [lo, hi]: bit 0 picks x, bit 1 y, bit 2 z.
Vec3 BoxCorner(const Vec3& lo, const Vec3& hi, int i) {
  return Vec3((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
}

Colour SideColour(const RenderStyle& style, int side) {
  return side < 0 ? style.left : side > 0 ? style.right : style.centre;
}

}  // namespace

SkeletonMesh BuildSkeletonMesh(const Skeleton& skeleton, std::span<const Transform> models,
                               const RenderStyle& style, double size_m) {
  SkeletonMesh mesh;
  const int n = std::min(skeleton.num_joints(), static_cast<int>(models.size()));
  if (n == 0) return mesh;
  Vec3 lo = models[0].translation_m, hi = lo;
  for (int j = 0; j < n; ++j) {
    lo = lo.cwiseMin(models[static_cast<size_t>(j)].translation_m);
    hi = hi.cwiseMax(models[static_cast<size_t>(j)].translation_m);
  }
  double size = size_m > 0.0 ? size_m : (hi - lo).norm();
  if (!(size > 1e-6)) size = 1.0;  // a single joint, or all at one point
  const double joint_r = style.joint_radius_share * size;
  const double bone_r = style.bone_radius_share * size;
  mesh.lo_m = models[0].translation_m;
  mesh.hi_m = mesh.lo_m;
  mesh.vertices.reserve(static_cast<size_t>(n) * 6 *
                        (kSphereRings * kSphereSegments + kCylinderSides) *
                        SkeletonMesh::kFloatsPerVertex);
  for (int j = 0; j < n; ++j) {
    const int side = JointSide(skeleton.name(j));
    const Vec3& p = models[static_cast<size_t>(j)].translation_m;
    const int parent = skeleton.parent(j);
    if (parent >= 0 && parent < n) {
      const Vec3& q = models[static_cast<size_t>(parent)].translation_m;
      // A bone takes the side of its child joint: the upper arm is the
      // elbow's, the collarbone the shoulder's.
      if ((p - q).norm() > 1e-9) PushCylinder(q, p, bone_r, SideColour(style, side), &mesh);
    }
    PushSphere(p, joint_r, SideColour(style, side), &mesh);
  }
  return mesh;
}

Camera ViewCamera(View view, const Eigen::Vector3d& lo_m, const Eigen::Vector3d& hi_m, int width_px,
                  int height_px, double fill) {
  Camera c;
  c.projection = Projection::kOrthographic;
  c.width_mm = std::max(width_px, 1);
  c.height_mm = std::max(height_px, 1);
  c.target_m = 0.5 * (lo_m + hi_m);
  switch (view) {
    case View::kFront:
      break;
    case View::kSide:
      c.yaw_rad = 0.5 * std::numbers::pi;
      break;
    case View::kTop:
      c.pitch_rad = Camera::kMaxPitchRad;
      break;
  }
  // The box's extent along the screen's axes (its corners projected).
  double half_w = 0.0, half_h = 0.0, half_d = 0.0;
  for (int i = 0; i < 8; ++i) {
    const Vec3 d = BoxCorner(lo_m, hi_m, i) - c.target_m;
    half_w = std::max(half_w, std::abs(d.dot(c.Right())));
    half_h = std::max(half_h, std::abs(d.dot(c.Up())));
    half_d = std::max(half_d, std::abs(d.dot(c.Forward())));
  }
  const double aspect = c.width_mm / c.height_mm;
  const double f = fill > 0.0 && fill <= 1.0 ? fill : 0.85;
  c.ortho_height_m = std::max({2.0 * half_h / f, 2.0 * half_w / (f * aspect), 1e-3});
  // The eye outside the box, so that every depth is positive.
  c.distance_m = std::max(2.0 * half_d + 1.0, Camera::kMinDistanceM);
  return c;
}

Eigen::Matrix4d ClipFromModel(const Camera& camera, double near_m, double far_m) {
  const Vec3 r = camera.Right(), u = camera.Up(), f = camera.Forward(), eye = camera.Eye();
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();  // model -> (right, up, depth, 1)
  view.block<1, 3>(0, 0) = r.transpose();
  view.block<1, 3>(1, 0) = u.transpose();
  view.block<1, 3>(2, 0) = f.transpose();
  view(0, 3) = -r.dot(eye);
  view(1, 3) = -u.dot(eye);
  view(2, 3) = -f.dot(eye);
  const double aspect = camera.width_mm / camera.height_mm;
  Eigen::Matrix4d projection = Eigen::Matrix4d::Zero();
  const double range = far_m - near_m;
  if (camera.projection == Projection::kOrthographic) {
    const double half_h = 0.5 * camera.ortho_height_m;
    projection(0, 0) = 1.0 / (half_h * aspect);
    projection(1, 1) = 1.0 / half_h;
    projection(2, 2) = 2.0 / range;
    projection(2, 3) = -(far_m + near_m) / range;
    projection(3, 3) = 1.0;
  } else {
    const double t = std::tan(0.5 * camera.fov_y_rad);
    projection(0, 0) = 1.0 / (t * aspect);
    projection(1, 1) = 1.0 / t;
    projection(2, 2) = (far_m + near_m) / range;
    projection(2, 3) = -2.0 * far_m * near_m / range;
    projection(3, 2) = 1.0;  // w = depth
  }
  return projection * view;
}

namespace {

constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec3 colour;
uniform mat4 clip_from_model;
out vec3 v_normal;
out vec3 v_colour;
void main() {
  gl_Position = clip_from_model * vec4(position, 1.0);
  v_normal = normal;
  v_colour = colour;
}
)";

// A light at the eye: full colour where the surface faces the viewer. Both
// sides are lit, so a document's mesh whose normals point inwards still
// shows its shape.
constexpr const char* kFragmentShader = R"(#version 330 core
in vec3 v_normal;
in vec3 v_colour;
uniform vec3 to_eye;
uniform vec3 ambient;
out vec4 frag;
void main() {
  float lit = abs(dot(normalize(v_normal), to_eye));
  frag = vec4(v_colour * (ambient + (vec3(1.0) - ambient) * lit), 1.0);
}
)";

}  // namespace

struct SkeletonRenderer::State {
  GlFunctions gl;
  GLuint program = 0;
  GLuint vao = 0;
  GLuint vbo = 0;
  GLint clip_from_model = -1;
  GLint to_eye = -1;
  GLint ambient = -1;

  ~State() {
    if (vbo != 0) gl.DeleteBuffers(1, &vbo);
    if (vao != 0) gl.DeleteVertexArrays(1, &vao);
    if (program != 0) gl.DeleteProgram(program);
  }

  Result<GLuint> Compile(GLenum kind, const char* source) {
    const GLuint shader = gl.CreateShader(kind);
    gl.ShaderSource(shader, 1, &source, nullptr);
    gl.CompileShader(shader);
    GLint ok = GL_FALSE;
    gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (ok != GL_TRUE) {
      std::array<char, 2048> log{};
      gl.GetShaderInfoLog(shader, static_cast<GLsizei>(log.size()), nullptr, log.data());
      gl.DeleteShader(shader);
      return Fail(
          ErrorCode::kUnsupported,
          std::string("the OpenGL driver did not compile the renderer's shader: ") + log.data());
    }
    return shader;
  }

  Result<void> Check(const char* what) const {
    const GLenum e = gl.GetError();
    if (e == GL_NO_ERROR) return {};
    return Fail(ErrorCode::kUnsupported,
                std::string("OpenGL error ") + std::to_string(e) + " while " + what);
  }
};

SkeletonRenderer::SkeletonRenderer(std::unique_ptr<State> state) : state_(std::move(state)) {}
SkeletonRenderer::SkeletonRenderer(SkeletonRenderer&&) noexcept = default;
SkeletonRenderer& SkeletonRenderer::operator=(SkeletonRenderer&&) noexcept = default;
SkeletonRenderer::~SkeletonRenderer() = default;

Result<SkeletonRenderer> SkeletonRenderer::Create(const GlContext& context) {
  auto gl = GlFunctions::Load(context.Loader());
  if (!gl) return Fail(gl.error());
  auto s = std::make_unique<State>();
  s->gl = *gl;
  auto vs = s->Compile(GL_VERTEX_SHADER, kVertexShader);
  if (!vs) return Fail(vs.error());
  auto fs = s->Compile(GL_FRAGMENT_SHADER, kFragmentShader);
  if (!fs) {
    s->gl.DeleteShader(*vs);
    return Fail(fs.error());
  }
  s->program = s->gl.CreateProgram();
  s->gl.AttachShader(s->program, *vs);
  s->gl.AttachShader(s->program, *fs);
  s->gl.LinkProgram(s->program);
  s->gl.DeleteShader(*vs);
  s->gl.DeleteShader(*fs);
  GLint linked = GL_FALSE;
  s->gl.GetProgramiv(s->program, GL_LINK_STATUS, &linked);
  if (linked != GL_TRUE) {
    std::array<char, 2048> log{};
    s->gl.GetProgramInfoLog(s->program, static_cast<GLsizei>(log.size()), nullptr, log.data());
    return Fail(
        ErrorCode::kUnsupported,
        std::string("the OpenGL driver did not link the renderer's program: ") + log.data());
  }
  s->clip_from_model = s->gl.GetUniformLocation(s->program, "clip_from_model");
  s->to_eye = s->gl.GetUniformLocation(s->program, "to_eye");
  s->ambient = s->gl.GetUniformLocation(s->program, "ambient");
  s->gl.GenVertexArrays(1, &s->vao);
  s->gl.GenBuffers(1, &s->vbo);
  s->gl.BindVertexArray(s->vao);
  s->gl.BindBuffer(GL_ARRAY_BUFFER, s->vbo);
  constexpr GLsizei kStride = SkeletonMesh::kFloatsPerVertex * sizeof(float);
  for (GLuint attribute = 0; attribute < 3; ++attribute) {
    s->gl.EnableVertexAttribArray(attribute);
    // The offset of an attribute in the bound buffer travels as a pointer:
    // OpenGL's own convention for glVertexAttribPointer.
    s->gl.VertexAttribPointer(attribute, 3, GL_FLOAT, GL_FALSE, kStride,
                              reinterpret_cast<const void*>(3 * attribute * sizeof(float)));
  }
  s->gl.BindVertexArray(0);
  if (auto ok = s->Check("setting up the renderer"); !ok) return Fail(ok.error());
  return SkeletonRenderer(std::move(s));
}

Result<void> SkeletonRenderer::Draw(const SkeletonMesh& mesh, const Camera& camera,
                                    const RenderStyle& style, int width, int height) {
  const GlFunctions& gl = state_->gl;
  gl.Viewport(0, 0, width, height);
  gl.ClearColor(style.background.r, style.background.g, style.background.b, 1.0f);
  gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  if (mesh.vertex_count() == 0) return state_->Check("clearing");
  // Depth range: the mesh's box seen from the eye, with a margin.
  double near_m = 0.0, far_m = 0.0;
  bool first = true;
  for (int i = 0; i < 8; ++i) {
    const double d = camera.Depth(BoxCorner(mesh.lo_m, mesh.hi_m, i));
    near_m = first ? d : std::min(near_m, d);
    far_m = first ? d : std::max(far_m, d);
    first = false;
  }
  const double margin = 0.01 * (far_m - near_m) + 1e-3;
  near_m -= margin;
  far_m += margin;
  if (camera.projection == Projection::kPerspective) near_m = std::max(near_m, 1e-3);
  const Eigen::Matrix4f clip = ClipFromModel(camera, near_m, far_m).cast<float>();
  const Eigen::Vector3f to_eye = (-camera.Forward()).cast<float>();
  const float ambient[3] = {static_cast<float>(style.ambient), static_cast<float>(style.ambient),
                            static_cast<float>(style.ambient)};
  gl.Enable(GL_DEPTH_TEST);
  gl.DepthFunc(GL_LESS);
  gl.UseProgram(state_->program);
  gl.UniformMatrix4fv(state_->clip_from_model, 1, GL_FALSE, clip.data());  // column-major
  gl.Uniform3fv(state_->to_eye, 1, to_eye.data());
  gl.Uniform3fv(state_->ambient, 1, ambient);
  gl.BindVertexArray(state_->vao);
  gl.BindBuffer(GL_ARRAY_BUFFER, state_->vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.vertices.size() * sizeof(float)),
                mesh.vertices.data(), GL_STREAM_DRAW);
  gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(mesh.vertex_count()));
  gl.BindVertexArray(0);
  gl.UseProgram(0);
  return state_->Check("drawing the figure");
}

Result<Image> SkeletonRenderer::ReadPixels(int width, int height) const {
  const GlFunctions& gl = state_->gl;
  gl.Finish();
  Image bottom_up(width, height);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, bottom_up.rgba.data());
  if (auto ok = state_->Check("reading the image back"); !ok) return Fail(ok.error());
  Image out(width, height);
  const size_t row = 4 * static_cast<size_t>(width);
  for (int y = 0; y < height; ++y) {
    std::copy_n(bottom_up.rgba.data() + row * static_cast<size_t>(height - 1 - y), row,
                out.rgba.data() + row * static_cast<size_t>(y));
  }
  return out;
}

namespace {

// The pose's and the rest pose's model transforms, and the rest pose's size
// (the diagonal of its joints' box): what both meshes of a figure need.
struct FigureFrames {
  std::vector<Transform> models, rest_models;
  double size_m = 0.0;
};

Result<FigureFrames> Frames(const Skeleton& skeleton, const Pose& pose) {
  const size_t n = static_cast<size_t>(skeleton.num_joints());
  FigureFrames f;
  f.models.resize(n);
  f.rest_models.resize(n);
  if (!LocalToModel(skeleton, pose, f.models)) {
    return Fail(ErrorCode::kInvalidArgument,
                "the pose has " + std::to_string(pose.local_rotations.size()) +
                    " joint rotations; the skeleton has " + std::to_string(n) + " joints");
  }
  if (!LocalToModel(skeleton, Pose::Rest(skeleton), f.rest_models)) {
    return Fail(ErrorCode::kInvalidArgument, "the skeleton's rest pose does not fit it");
  }
  Vec3 lo = f.rest_models.empty() ? Vec3::Zero() : f.rest_models[0].translation_m, hi = lo;
  for (const Transform& m : f.rest_models) {
    lo = lo.cwiseMin(m.translation_m);
    hi = hi.cwiseMax(m.translation_m);
  }
  f.size_m = (hi - lo).norm();
  return f;
}

SkeletonMesh Posed(const Skeleton& skeleton, const FigureFrames& f, const RenderStyle& style,
                   const FigureMeshes* meshes) {
  SkeletonMesh mesh = BuildSkeletonMesh(skeleton, f.models, style, f.size_m);
  if (meshes != nullptr) AppendPosedMeshes(*meshes, f.rest_models, f.models, style.mesh, &mesh);
  return mesh;
}

}  // namespace

Result<SkeletonMesh> BuildPosedMesh(const Skeleton& skeleton, const Pose& pose,
                                    const RenderStyle& style, const FigureMeshes* meshes) {
  auto frames = Frames(skeleton, pose);
  if (!frames) return Fail(frames.error());
  return Posed(skeleton, *frames, style, meshes);
}

Result<Figure> BuildFigure(const Skeleton& skeleton, const Pose& pose, const RenderStyle& style,
                           const FigureMeshes* meshes) {
  auto frames = Frames(skeleton, pose);
  if (!frames) return Fail(frames.error());
  Figure figure;
  figure.posed = Posed(skeleton, *frames, style, meshes);
  figure.rest = BuildSkeletonMesh(skeleton, frames->rest_models, style, frames->size_m);
  if (meshes != nullptr) {
    AppendPosedMeshes(*meshes, frames->rest_models, frames->rest_models, style.mesh, &figure.rest);
  }
  return figure;
}

Camera FigureCamera(const Figure& figure, View view, int width_px, int height_px) {
  return ViewCamera(view, figure.rest.lo_m.cwiseMin(figure.posed.lo_m),
                    figure.rest.hi_m.cwiseMax(figure.posed.hi_m), width_px, height_px);
}

Result<Rendering> RenderPose(const Skeleton& skeleton, const Pose& pose,
                             const RenderOptions& options) {
  auto figure = BuildFigure(skeleton, pose, options.style, options.meshes);
  if (!figure) return Fail(figure.error());
  auto context = OsMesaContext::Create(options.width, options.height);
  if (!context) return Fail(context.error());
  auto renderer = SkeletonRenderer::Create(**context);
  if (!renderer) return Fail(renderer.error());
  const Camera camera = FigureCamera(*figure, options.view, options.width, options.height);
  if (auto drawn =
          renderer->Draw(figure->posed, camera, options.style, options.width, options.height);
      !drawn) {
    return Fail(drawn.error());
  }
  auto image = renderer->ReadPixels(options.width, options.height);
  if (!image) return Fail(image.error());
  return Rendering{std::move(*image), camera};
}

}  // namespace pb::gui

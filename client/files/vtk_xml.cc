#include "client/files/vtk_xml.h"

#include <cstdlib>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/common/xml_escape.h"
#include "client/files/little_endian.h"

namespace eddy::files {

using client::XmlEscape;
namespace {

constexpr char kFileHeader[] = "<?xml version=\"1.0\"?>\n";

// The shortest of %.15g, %.16g, %.17g that reads back as `value`.
std::string RoundTrip(double value) {
  for (int digits = 15; digits < 17; ++digits) {
    std::string text = absl::StrFormat("%.*g", digits, value);
    if (std::strtod(text.c_str(), nullptr) == value) return text;
  }
  return absl::StrFormat("%.17g", value);
}

int ElementBytes(VtkType type) {
  return type == VtkType::kFloat32 || type == VtkType::kInt32 ? 4 : 8;
}

// Gathers the appended arrays: each DataArray element points at its block.
class AppendedData {
 public:
  // The <DataArray .../> element of `a`, its block added to the data.
  std::string Element(const VtkDataArray& a, const std::string& indent) {
    std::string e = absl::StrFormat("%s<DataArray type=\"%s\" Name=\"%s\"", indent,
                                    VtkTypeName(a.type), XmlEscape(a.name));
    if (a.components != 1) absl::StrAppend(&e, " NumberOfComponents=\"", a.components, "\"");
    absl::StrAppend(&e, " format=\"appended\" offset=\"", data_.size(), "\"/>\n");
    PutLe<uint64_t>(&data_, a.bytes.size());
    data_ += a.bytes;
    return e;
  }
  // The <AppendedData> element with every block.
  std::string Element() const {
    return absl::StrCat("  <AppendedData encoding=\"raw\">\n   _", data_, "\n  </AppendedData>\n");
  }

 private:
  std::string data_;
};

std::string FieldData(const std::vector<VtkFieldValue>& values, const std::string& indent) {
  if (values.empty()) return "";
  std::string x = absl::StrCat(indent, "<FieldData>\n");
  for (const VtkFieldValue& v : values) {
    const char* type = std::holds_alternative<int64_t>(v.value)    ? "Int64"
                       : std::holds_alternative<uint64_t>(v.value) ? "UInt64"
                                                                   : "Float64";
    const std::string text = std::visit(
        [](auto value) {
          if constexpr (std::is_same_v<decltype(value), double>) {
            return RoundTrip(value);
          } else {
            return absl::StrCat(value);
          }
        },
        v.value);
    absl::StrAppendFormat(
        &x,
        "%s  <DataArray type=\"%s\" Name=\"%s\" NumberOfTuples=\"1\" format=\"ascii\">%s"
        "</DataArray>\n",
        indent, type, XmlEscape(v.name), text);
  }
  return x + indent + "</FieldData>\n";
}

// <PointData Vectors="..." Scalars="..." Tensors="..."> with the arrays.
std::string PointData(const std::vector<VtkDataArray>& arrays, AppendedData& appended,
                      const std::string& indent) {
  std::string attributes;
  bool vectors = false, scalars = false, tensors = false;
  for (const VtkDataArray& a : arrays) {
    bool* seen = a.components == 3   ? &vectors
                 : a.components == 1 ? &scalars
                 : a.components == 9 ? &tensors
                                     : nullptr;
    if (seen == nullptr || *seen) continue;
    *seen = true;
    absl::StrAppend(&attributes, " ",
                    a.components == 3   ? "Vectors"
                    : a.components == 1 ? "Scalars"
                                        : "Tensors",
                    "=\"", XmlEscape(a.name), "\"");
  }
  std::string x = absl::StrCat(indent, "<PointData", attributes, ">\n");
  for (const VtkDataArray& a : arrays) x += appended.Element(a, indent + "  ");
  return x + indent + "</PointData>\n";
}

std::string FileStart(const char* type) {
  return absl::StrCat(kFileHeader, "<VTKFile type=\"", type,
                      "\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
}

}  // namespace

const char* VtkTypeName(VtkType type) {
  switch (type) {
    case VtkType::kFloat32:
      return "Float32";
    case VtkType::kFloat64:
      return "Float64";
    case VtkType::kInt32:
      return "Int32";
    case VtkType::kInt64:
      return "Int64";
    case VtkType::kUInt64:
      return "UInt64";
  }
  return "";
}

VtkDataArray VtkFloat32Array(std::string name, int components, const std::vector<float>& values) {
  return {std::move(name), VtkType::kFloat32, components, Bytes(values.data(), values.size())};
}

VtkDataArray VtkFloat64Array(std::string name, int components, const std::vector<double>& values) {
  return {std::move(name), VtkType::kFloat64, components, Bytes(values.data(), values.size())};
}

std::string VtkPolyDataFile(const VtkDataArray& points, const std::vector<VtkDataArray>& point_data,
                            const std::vector<VtkFieldValue>& field_data) {
  const uint64_t n = points.bytes.size() / (3 * ElementBytes(points.type));
  // Vertex cell i is point i: connectivity 0..n-1, end offsets 1..n.
  std::vector<int64_t> connectivity(n), offsets(n);
  for (uint64_t i = 0; i < n; ++i) {
    connectivity[i] = static_cast<int64_t>(i);
    offsets[i] = static_cast<int64_t>(i + 1);
  }
  AppendedData appended;
  std::string x = FileStart("PolyData");
  x += "  <PolyData>\n";
  x += FieldData(field_data, "    ");
  absl::StrAppendFormat(&x,
                        "    <Piece NumberOfPoints=\"%d\" NumberOfVerts=\"%d\" NumberOfLines=\"0\" "
                        "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
                        n, n);
  x += PointData(point_data, appended, "      ");
  x += "      <Points>\n";
  VtkDataArray named_points = points;
  named_points.components = 3;
  x += appended.Element(named_points, "        ");
  x += "      </Points>\n      <Verts>\n";
  x += appended.Element({"connectivity", VtkType::kInt64, 1, Bytes(connectivity.data(), n)},
                        "        ");
  x += appended.Element({"offsets", VtkType::kInt64, 1, Bytes(offsets.data(), n)}, "        ");
  x += "      </Verts>\n    </Piece>\n  </PolyData>\n";
  x += appended.Element();
  return x + "</VTKFile>\n";
}

std::string VtkImageDataFile(const VtkImageGeometry& g, const std::vector<VtkDataArray>& point_data,
                             const std::vector<VtkFieldValue>& field_data) {
  const std::string extent =
      absl::StrFormat("0 %d 0 %d 0 %d", g.counts[0] - 1, g.counts[1] - 1, g.counts[2] - 1);
  AppendedData appended;
  std::string x = FileStart("ImageData");
  absl::StrAppendFormat(&x,
                        "  <ImageData WholeExtent=\"%s\" Origin=\"%s %s %s\" "
                        "Spacing=\"%s %s %s\" Direction=\"1 0 0 0 1 0 0 0 1\">\n",
                        extent, RoundTrip(g.origin[0]), RoundTrip(g.origin[1]),
                        RoundTrip(g.origin[2]), RoundTrip(g.spacing[0]), RoundTrip(g.spacing[1]),
                        RoundTrip(g.spacing[2]));
  x += FieldData(field_data, "    ");
  absl::StrAppend(&x, "    <Piece Extent=\"", extent, "\">\n");
  x += PointData(point_data, appended, "      ");
  x += "      <CellData>\n      </CellData>\n    </Piece>\n  </ImageData>\n";
  x += appended.Element();
  return x + "</VTKFile>\n";
}

std::string PvdCollection(const std::vector<PvdDataSet>& datasets) {
  std::string x = absl::StrCat(
      kFileHeader, "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n",
      "  <Collection>\n");
  for (const PvdDataSet& d : datasets) {
    absl::StrAppendFormat(&x, "    <DataSet timestep=\"%s\" group=\"\" part=\"0\" file=\"%s\"/>\n",
                          RoundTrip(d.time), XmlEscape(d.file));
  }
  return x + "  </Collection>\n</VTKFile>\n";
}

}  // namespace eddy::files

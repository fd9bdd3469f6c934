#include "core/hdf5_file.h"

#include <hdf5.h>

#include <cmath>

#include "core/check.h"

namespace splash::core {
namespace {

struct SilenceHdf5 {
  SilenceHdf5() {
    // No library shutdown at exit: after a failed flush (a full disk) the file stays open inside
    // HDF5 and H5_term_library's second attempt to close it crashes (HDF5 1.10, exit 139).
    // Every file splash completes is closed explicitly; a file still open at exit is a temporary
    // of a failed write, removed by core::AtomicOutput. Must precede every other HDF5 call.
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
};
void Silence() { static SilenceHdf5 once; }

std::string JoinPath(const std::string& group, const std::string& name) {
  return group == "/" ? "/" + name : group + "/" + name;
}

Status WriteStringAttr(hid_t obj, const std::string& name, const std::string& value,
                       const std::string& where) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  H5Id type(H5Tcopy(H5T_C_S1), H5Id::Kind::kDatatype);
  H5Tset_size(type.get(), value.empty() ? 1 : value.size());
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  H5Id space(H5Screate(H5S_SCALAR), H5Id::Kind::kDataspace);
  H5Id attr(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
            H5Id::Kind::kAttribute);
  if (!attr.valid()) return Fail(ErrorCode::kIo, "{}: cannot create attribute '{}'", where, name);
  std::string buf = value.empty() ? std::string(1, '\0') : value;
  if (H5Awrite(attr.get(), type.get(), buf.data()) < 0) {
    return Fail(ErrorCode::kIo, "{}: cannot write attribute '{}'", where, name);
  }
  return Ok();
}

Result<std::string> ReadStringAttr(hid_t obj, const std::string& name, const std::string& where) {
  if (H5Aexists(obj, name.c_str()) <= 0) {
    return Fail(ErrorCode::kData, "{}: missing attribute '{}'", where, name);
  }
  H5Id attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Id::Kind::kAttribute);
  H5Id type(H5Aget_type(attr.get()), H5Id::Kind::kDatatype);
  if (H5Tget_class(type.get()) != H5T_STRING) {
    return Fail(ErrorCode::kData, "{}: attribute '{}' is not a string", where, name);
  }
  if (H5Tis_variable_str(type.get()) > 0) {
    char* s = nullptr;
    H5Id mem(H5Tcopy(H5T_C_S1), H5Id::Kind::kDatatype);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    if (H5Aread(attr.get(), mem.get(), &s) < 0) {
      return Fail(ErrorCode::kIo, "{}: cannot read attribute '{}'", where, name);
    }
    std::string out = s ? s : "";
    H5free_memory(s);
    return out;
  }
  size_t n = H5Tget_size(type.get());
  std::string buf(n, '\0');
  if (H5Aread(attr.get(), type.get(), buf.data()) < 0) {
    return Fail(ErrorCode::kIo, "{}: cannot read attribute '{}'", where, name);
  }
  buf.resize(std::strlen(buf.c_str()));
  return buf;
}

template <typename T>
Status WriteNumericAttr(hid_t obj, const std::string& name, T value, hid_t type,
                        const std::string& where) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  H5Id space(H5Screate(H5S_SCALAR), H5Id::Kind::kDataspace);
  H5Id attr(H5Acreate2(obj, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
            H5Id::Kind::kAttribute);
  if (!attr.valid() || H5Awrite(attr.get(), type, &value) < 0) {
    return Fail(ErrorCode::kIo, "{}: cannot write attribute '{}'", where, name);
  }
  return Ok();
}

Status WriteDataset(hid_t parent, const std::string& name, hid_t mem_type, hid_t file_type,
                    const void* data, size_t n, const std::string& unit, const std::string& where,
                    const std::vector<hsize_t>& shape = {}) {
  std::vector<hsize_t> dims = shape.empty() ? std::vector<hsize_t>{n} : shape;
  H5Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
             H5Id::Kind::kDataspace);
  H5Id dset(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT,
                       H5P_DEFAULT),
            H5Id::Kind::kDataset);
  if (!dset.valid()) return Fail(ErrorCode::kIo, "{}: cannot create dataset", where);
  if (n > 0 && H5Dwrite(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    return Fail(ErrorCode::kIo, "{}: cannot write dataset", where);
  }
  return WriteStringAttr(dset.get(), "unit", unit, where);
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) s += (i ? "," : "") + names[i];
  return s;
}

}  // namespace

H5Id& H5Id::operator=(H5Id&& o) noexcept {
  if (this != &o) {
    Reset();
    id_ = o.id_;
    kind_ = o.kind_;
    o.id_ = -1;
  }
  return *this;
}

void H5Id::Reset() {
  if (id_ < 0) return;
  switch (kind_) {
    case Kind::kFile:
      H5Fclose(id_);
      break;
    case Kind::kGroup:
      H5Gclose(id_);
      break;
    case Kind::kDataset:
      H5Dclose(id_);
      break;
    case Kind::kDataspace:
      H5Sclose(id_);
      break;
    case Kind::kAttribute:
      H5Aclose(id_);
      break;
    case Kind::kDatatype:
      H5Tclose(id_);
      break;
    case Kind::kPlist:
      H5Pclose(id_);
      break;
    case Kind::kNone:
      break;
  }
  id_ = -1;
}

std::string H5Group::Where(const std::string& name) const {
  return file_ + ":" + JoinPath(path_, name);
}

Result<H5Group> H5Group::CreateGroup(const std::string& name) {
  H5Id g(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Id::Kind::kGroup);
  if (!g.valid()) return Fail(ErrorCode::kIo, "{}: cannot create group", Where(name));
  return H5Group(std::move(g), file_, JoinPath(path_, name));
}

Result<H5Group> H5Group::OpenGroup(const std::string& name) const {
  if (!Has(name)) return Fail(ErrorCode::kData, "{}: missing group", Where(name));
  H5Id g(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), H5Id::Kind::kGroup);
  if (!g.valid()) return Fail(ErrorCode::kData, "{}: not a group", Where(name));
  return H5Group(std::move(g), file_, JoinPath(path_, name));
}

Result<H5Group> H5Group::RequireGroup(const std::string& name) {
  return Has(name) ? OpenGroup(name) : CreateGroup(name);
}

bool H5Group::Has(const std::string& name) const {
  return H5Lexists(id(), name.c_str(), H5P_DEFAULT) > 0;
}

Result<std::vector<std::string>> H5Group::Children() const {
  std::vector<std::string> names;
  auto cb = [](hid_t, const char* n, const H5L_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(n);
    return 0;
  };
  if (H5Literate(id(), H5_INDEX_NAME, H5_ITER_INC, nullptr, cb, &names) < 0) {
    return Fail(ErrorCode::kIo, "{}: cannot list group", Where(""));
  }
  return names;
}

Status H5Group::SetAttribute(const std::string& name, const std::string& value) {
  return WriteStringAttr(id(), name, value, file_ + ":" + path_);
}
Status H5Group::SetAttribute(const std::string& name, double value) {
  return WriteNumericAttr(id(), name, value, H5T_NATIVE_DOUBLE, file_ + ":" + path_);
}
Status H5Group::SetAttribute(const std::string& name, int64_t value) {
  return WriteNumericAttr(id(), name, value, H5T_NATIVE_INT64, file_ + ":" + path_);
}
bool H5Group::HasAttribute(const std::string& name) const {
  return H5Aexists(id(), name.c_str()) > 0;
}
Result<std::string> H5Group::GetStringAttribute(const std::string& name) const {
  return ReadStringAttr(id(), name, file_ + ":" + path_);
}
Result<double> H5Group::GetDoubleAttribute(const std::string& name) const {
  if (!HasAttribute(name)) {
    return Fail(ErrorCode::kData, "{}:{}: missing attribute '{}'", file_, path_, name);
  }
  H5Id attr(H5Aopen(id(), name.c_str(), H5P_DEFAULT), H5Id::Kind::kAttribute);
  double v = NAN;
  if (H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &v) < 0) {
    return Fail(ErrorCode::kData, "{}:{}: attribute '{}' is not numeric", file_, path_, name);
  }
  return v;
}

Status H5Group::WriteColumn(const std::string& name, std::span<const double> values,
                            const std::string& unit) {
  return WriteDataset(id(), name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, values.data(), values.size(),
                      unit, Where(name));
}

Status H5Group::WriteIntColumn(const std::string& name, std::span<const int64_t> values,
                               const std::string& unit) {
  return WriteDataset(id(), name, H5T_NATIVE_INT64, H5T_STD_I64LE, values.data(), values.size(),
                      unit, Where(name));
}

Status H5Group::WriteArray(const std::string& name, std::span<const double> values,
                           const std::vector<size_t>& shape, const std::string& unit) {
  size_t n = 1;
  std::vector<hsize_t> dims;
  for (size_t s : shape) {
    n *= s;
    dims.push_back(s);
  }
  if (n != values.size()) {
    return Fail(ErrorCode::kInvalidArgument, "{}: {} values for shape of {} elements", Where(name),
                values.size(), n);
  }
  return WriteDataset(id(), name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, values.data(), n, unit,
                      Where(name), dims);
}

Status H5Group::SetAttribute(const std::string& name, const std::vector<int64_t>& values) {
  if (H5Aexists(id(), name.c_str()) > 0) H5Adelete(id(), name.c_str());
  hsize_t dims[1] = {values.size()};
  H5Id space(H5Screate_simple(1, dims, nullptr), H5Id::Kind::kDataspace);
  H5Id attr(H5Acreate2(id(), name.c_str(), H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
            H5Id::Kind::kAttribute);
  if (!attr.valid() || H5Awrite(attr.get(), H5T_NATIVE_INT64, values.data()) < 0) {
    return Fail(ErrorCode::kIo, "{}:{}: cannot write attribute '{}'", file_, path_, name);
  }
  return Ok();
}

Status H5Group::SetAttribute(const std::string& name, const std::vector<std::string>& values) {
  if (H5Aexists(id(), name.c_str()) > 0) H5Adelete(id(), name.c_str());
  std::vector<const char*> ptrs;
  for (const auto& s : values) ptrs.push_back(s.c_str());
  H5Id type(H5Tcopy(H5T_C_S1), H5Id::Kind::kDatatype);
  H5Tset_size(type.get(), H5T_VARIABLE);
  hsize_t dims[1] = {values.size()};
  H5Id space(H5Screate_simple(1, dims, nullptr), H5Id::Kind::kDataspace);
  H5Id attr(H5Acreate2(id(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
            H5Id::Kind::kAttribute);
  if (!attr.valid() || H5Awrite(attr.get(), type.get(), ptrs.data()) < 0) {
    return Fail(ErrorCode::kIo, "{}:{}: cannot write attribute '{}'", file_, path_, name);
  }
  return Ok();
}

Status H5Group::WriteScalar(const std::string& name, double value, const std::string& unit) {
  return WriteColumn(name, std::span<const double>(&value, 1), unit);
}

Result<std::vector<double>> H5Group::ReadColumn(const std::string& name, std::string* unit,
                                                bool* integer) const {
  if (!Has(name)) return Fail(ErrorCode::kData, "{}: missing dataset", Where(name));
  H5Id dset(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), H5Id::Kind::kDataset);
  if (!dset.valid()) return Fail(ErrorCode::kData, "{}: not a dataset", Where(name));
  H5Id space(H5Dget_space(dset.get()), H5Id::Kind::kDataspace);
  int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != 1)
    return Fail(ErrorCode::kData, "{}: expected a 1-D dataset, rank {}", Where(name), rank);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space.get(), &n, nullptr);
  H5Id type(H5Dget_type(dset.get()), H5Id::Kind::kDatatype);
  H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) {
    return Fail(ErrorCode::kData, "{}: dataset is not numeric", Where(name));
  }
  if (integer != nullptr) *integer = (cls == H5T_INTEGER);
  std::vector<double> out(n);
  if (n > 0 &&
      H5Dread(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) {
    return Fail(ErrorCode::kIo, "{}: cannot read dataset", Where(name));
  }
  if (unit != nullptr) {
    auto u = ReadStringAttr(dset.get(), "unit", Where(name));
    *unit = u ? *u : "";
  }
  return out;
}

Result<double> H5Group::ReadScalar(const std::string& name, std::string* unit) const {
  auto v = ReadColumn(name, unit);
  if (!v) return tl::unexpected(v.error());
  if (v->size() != 1) {
    return Fail(ErrorCode::kData, "{}: expected a scalar, found {} values", Where(name), v->size());
  }
  return v->front();
}

Status H5Group::WriteTable(const std::string& name, const Table& table) {
  SPLASH_RETURN_IF_ERROR(table.Validate());
  auto g = CreateGroup(name);
  if (!g) return tl::unexpected(g.error());
  std::vector<std::string> names;
  for (const Column& c : table.columns()) {
    names.push_back(c.name);
    if (c.integer) {
      std::vector<int64_t> iv(c.values.begin(), c.values.end());
      SPLASH_RETURN_IF_ERROR(g->WriteIntColumn(c.name, iv, c.unit));
    } else {
      SPLASH_RETURN_IF_ERROR(g->WriteColumn(c.name, c.values, c.unit));
    }
  }
  return g->SetAttribute("columns", JoinNames(names));
}

Result<Table> H5Group::ReadTable(const std::string& name) const {
  auto g = OpenGroup(name);
  if (!g) return tl::unexpected(g.error());
  std::vector<std::string> names;
  if (g->HasAttribute("columns")) {
    auto cols = g->GetStringAttribute("columns");
    if (!cols) return tl::unexpected(cols.error());
    std::string cur;
    for (char c : *cols + ",") {
      if (c == ',') {
        if (!cur.empty()) names.push_back(cur);
        cur.clear();
      } else {
        cur.push_back(c);
      }
    }
  } else {
    auto ch = g->Children();
    if (!ch) return tl::unexpected(ch.error());
    names = *ch;
  }
  Table t;
  for (const std::string& n : names) {
    std::string unit;
    bool integer = false;
    auto v = g->ReadColumn(n, &unit, &integer);
    if (!v) return tl::unexpected(v.error());
    t.AddColumn(n, unit, std::move(*v), integer);
  }
  SPLASH_RETURN_IF_ERROR(
      t.Validate().map_error([&](const Error& e) { return e.WithContext(Where(name)); }));
  return t;
}

Result<H5File> H5File::Create(const std::filesystem::path& path) {
  Silence();
  H5Id f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Id::Kind::kFile);
  if (!f.valid()) return Fail(ErrorCode::kIo, "{}: cannot create HDF5 file", path.string());
  H5Id root(H5Gopen2(f.get(), "/", H5P_DEFAULT), H5Id::Kind::kGroup);
  return H5File(std::move(f), H5Group(std::move(root), path.string(), "/"));
}

Result<H5File> H5File::Open(const std::filesystem::path& path, bool writable) {
  Silence();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return Fail(ErrorCode::kIo, "{}: no such file", path.string());
  }
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    return Fail(ErrorCode::kData, "{}: not an HDF5 file", path.string());
  }
  H5Id f(H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, H5P_DEFAULT),
         H5Id::Kind::kFile);
  if (!f.valid()) return Fail(ErrorCode::kIo, "{}: cannot open HDF5 file", path.string());
  H5Id root(H5Gopen2(f.get(), "/", H5P_DEFAULT), H5Id::Kind::kGroup);
  return H5File(std::move(f), H5Group(std::move(root), path.string(), "/"));
}

Status H5File::Close() {
  if (!file_.valid()) return Ok();
  std::string name = root_.file();
  root_ = H5Group(H5Id(), name, "/");
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) {
    file_.Reset();  // release the id (the close may fail too: the error below stands)
    return Fail(ErrorCode::kIo, "{}: flush failed (disk full or write error)", name);
  }
  file_.Reset();
  return Ok();
}

Result<ExtendibleTable> ExtendibleTable::Create(H5Group& parent, const std::string& name,
                                                std::vector<ColumnSpec> columns,
                                                size_t chunk_rows) {
  SPLASH_CHECK(chunk_rows > 0);
  auto g = parent.CreateGroup(name);
  if (!g) return tl::unexpected(g.error());
  std::vector<H5Id> dsets;
  std::vector<std::string> names;
  for (const ColumnSpec& c : columns) {
    hsize_t dims[1] = {0};
    hsize_t maxdims[1] = {H5S_UNLIMITED};
    hsize_t chunk[1] = {chunk_rows};
    H5Id space(H5Screate_simple(1, dims, maxdims), H5Id::Kind::kDataspace);
    H5Id plist(H5Pcreate(H5P_DATASET_CREATE), H5Id::Kind::kPlist);
    H5Pset_chunk(plist.get(), 1, chunk);
    H5Pset_deflate(plist.get(), 4);
    H5Id d(H5Dcreate2(g->id(), c.name.c_str(), c.integer ? H5T_STD_I64LE : H5T_IEEE_F64LE,
                      space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT),
           H5Id::Kind::kDataset);
    std::string where = g->file() + ":" + g->path() + "/" + c.name;
    if (!d.valid()) return Fail(ErrorCode::kIo, "{}: cannot create dataset", where);
    SPLASH_RETURN_IF_ERROR(WriteStringAttr(d.get(), "unit", c.unit, where));
    dsets.push_back(std::move(d));
    names.push_back(c.name);
  }
  SPLASH_RETURN_IF_ERROR(g->SetAttribute("columns", JoinNames(names)));
  return ExtendibleTable(std::move(*g), std::move(columns), std::move(dsets));
}

Status ExtendibleTable::Append(const std::vector<std::vector<double>>& columns) {
  SPLASH_CHECK(columns.size() == specs_.size(), "{} columns given, table has {}", columns.size(),
               specs_.size());
  const size_t n = columns.empty() ? 0 : columns[0].size();
  if (n == 0) return Ok();
  for (size_t j = 0; j < columns.size(); ++j) {
    SPLASH_CHECK(columns[j].size() == n, "column '{}' has {} rows, expected {}", specs_[j].name,
                 columns[j].size(), n);
    hsize_t new_size[1] = {rows_ + n};
    std::string where = group_.file() + ":" + group_.path() + "/" + specs_[j].name;
    if (H5Dset_extent(datasets_[j].get(), new_size) < 0) {
      return Fail(ErrorCode::kIo, "{}: cannot extend dataset", where);
    }
    H5Id fspace(H5Dget_space(datasets_[j].get()), H5Id::Kind::kDataspace);
    hsize_t start[1] = {rows_};
    hsize_t count[1] = {n};
    H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
    H5Id mspace(H5Screate_simple(1, count, nullptr), H5Id::Kind::kDataspace);
    herr_t rc;
    if (specs_[j].integer) {
      std::vector<int64_t> iv(columns[j].begin(), columns[j].end());
      rc = H5Dwrite(datasets_[j].get(), H5T_NATIVE_INT64, mspace.get(), fspace.get(), H5P_DEFAULT,
                    iv.data());
    } else {
      rc = H5Dwrite(datasets_[j].get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), H5P_DEFAULT,
                    columns[j].data());
    }
    if (rc < 0) return Fail(ErrorCode::kIo, "{}: cannot append rows", where);
  }
  rows_ += n;
  return Ok();
}

}  // namespace splash::core

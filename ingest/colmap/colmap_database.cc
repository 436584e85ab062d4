#include "ingest/colmap/colmap_database.h"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <optional>
#include <set>

#include "core/rigid3d.h"
#include "util/error.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

// An open SQLite connection, closed by the destructor.
class SqliteConnection {
 public:
  explicit SqliteConnection(const fs::path& path) : path_(path) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
      const std::string message = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      Fail(path.string(), ": cannot open COLMAP database: ", message);
    }
  }
  ~SqliteConnection() { sqlite3_close_v2(db_); }
  SqliteConnection(const SqliteConnection&) = delete;
  SqliteConnection& operator=(const SqliteConnection&) = delete;

  void Exec(const std::string& sql) {
    char* error = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
      const std::string message = error ? error : sqlite3_errmsg(db_);
      sqlite3_free(error);
      Fail(path_.string(), ": SQL '", sql, "' failed: ", message);
    }
  }
  sqlite3* get() const { return db_; }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  sqlite3* db_ = nullptr;
};

// A prepared statement, finalized by the destructor.
class SqliteStatement {
 public:
  SqliteStatement(SqliteConnection& db, const std::string& sql) : db_(db), sql_(sql) {
    if (sqlite3_prepare_v2(db.get(), sql.c_str(), -1, &statement_, nullptr) != SQLITE_OK) {
      Fail(db.path().string(), ": cannot prepare '", sql, "': ", sqlite3_errmsg(db.get()));
    }
  }
  ~SqliteStatement() { sqlite3_finalize(statement_); }
  SqliteStatement(const SqliteStatement&) = delete;
  SqliteStatement& operator=(const SqliteStatement&) = delete;

  // Resets the statement for a new set of bindings.
  void Reset() {
    sqlite3_reset(statement_);
    sqlite3_clear_bindings(statement_);
  }
  void BindInt64(int index, int64_t value) { Bound(sqlite3_bind_int64(statement_, index, value)); }
  void BindDouble(int index, double value) { Bound(sqlite3_bind_double(statement_, index, value)); }
  void BindBlob(int index, const void* data, size_t bytes) {
    Bound(sqlite3_bind_blob(statement_, index, data, static_cast<int>(bytes), SQLITE_TRANSIENT));
  }
  // Steps once: true for a row, false when done; throws on an error.
  bool Step() {
    const int rc = sqlite3_step(statement_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    Fail(db_.path().string(), ": SQL '", sql_, "' failed: ", sqlite3_errmsg(db_.get()));
  }
  int64_t ColumnInt64(int column) const { return sqlite3_column_int64(statement_, column); }
  double ColumnDouble(int column) const { return sqlite3_column_double(statement_, column); }
  // The bytes of a blob column (empty for NULL).
  std::string ColumnBlob(int column) const {
    const void* data = sqlite3_column_blob(statement_, column);
    const int bytes = sqlite3_column_bytes(statement_, column);
    return data ? std::string(static_cast<const char*>(data), static_cast<size_t>(bytes)) : "";
  }
  std::string ColumnText(int column) const {
    const unsigned char* text = sqlite3_column_text(statement_, column);
    return text ? reinterpret_cast<const char*>(text) : "";
  }

 private:
  void Bound(int rc) {
    if (rc != SQLITE_OK) {
      Fail(db_.path().string(), ": cannot bind a value of '", sql_,
           "': ", sqlite3_errmsg(db_.get()));
    }
  }

  SqliteConnection& db_;
  std::string sql_;
  sqlite3_stmt* statement_ = nullptr;
};

// BEGIN IMMEDIATE on construction; ROLLBACK on destruction unless Commit() succeeded.
class SqliteTransaction {
 public:
  explicit SqliteTransaction(SqliteConnection& db) : db_(db) { db_.Exec("BEGIN IMMEDIATE"); }
  ~SqliteTransaction() {
    if (!committed_) sqlite3_exec(db_.get(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
  SqliteTransaction(const SqliteTransaction&) = delete;
  SqliteTransaction& operator=(const SqliteTransaction&) = delete;

  // Commits; throws (and the destructor rolls back) when the commit fails.
  void Commit() {
    db_.Exec("COMMIT");
    committed_ = true;
  }

 private:
  SqliteConnection& db_;
  bool committed_ = false;
};

// The column names of `table` (empty when there is no such table).
std::set<std::string> TableColumns(SqliteConnection& db, const std::string& table) {
  SqliteStatement info(db, "PRAGMA table_info(" + table + ")");
  std::set<std::string> columns;
  while (info.Step()) columns.insert(info.ColumnText(1));
  return columns;
}

ColmapPriorSchema DetectSchema(SqliteConnection& db) {
  const std::set<std::string> images = TableColumns(db, "images");
  if (images.empty()) Fail(db.path().string(), ": not a COLMAP database (no images table)");
  const auto has = [](const std::set<std::string>& columns, const char* name) {
    return columns.count(name) > 0;
  };
  if (has(images, "prior_qw") && has(images, "prior_tx") && has(images, "prior_ty") &&
      has(images, "prior_tz")) {
    return ColmapPriorSchema::kImageColumns;
  }
  const std::set<std::string> priors = TableColumns(db, "pose_priors");
  if (has(priors, "image_id") && has(priors, "position") && has(priors, "coordinate_system")) {
    return has(priors, "position_covariance") ? ColmapPriorSchema::kPosePriorsWithCovariance
                                              : ColmapPriorSchema::kPosePriors;
  }
  if (has(priors, "corr_data_id")) {
    Fail(db.path().string(),
         ": COLMAP database with rigs and frames (pose_priors.corr_data_id, COLMAP 3.12 or "
         "later) is not supported; use COLMAP 3.8 to 3.11");
  }
  Fail(db.path().string(),
       ": unknown COLMAP database schema: images has no prior_tx column and there is no "
       "pose_priors(image_id, position, coordinate_system) table");
}

std::map<std::string, int64_t> ImageIds(SqliteConnection& db) {
  SqliteStatement select(db, "SELECT image_id, name FROM images");
  std::map<std::string, int64_t> ids;
  while (select.Step()) ids[select.ColumnText(1)] = select.ColumnInt64(0);
  return ids;
}

}  // namespace

ColmapPriorSchema DetectColmapPriorSchema(const fs::path& database) {
  SqliteConnection db(database);
  return DetectSchema(db);
}

std::map<std::string, int64_t> ReadColmapImageIds(const fs::path& database) {
  SqliteConnection db(database);
  return ImageIds(db);
}

void WriteColmapCamerasAndPriors(const fs::path& database, const std::vector<Camera>& cameras,
                                 const std::vector<ColmapInputImage>& images) {
  SqliteConnection db(database);
  const ColmapPriorSchema schema = DetectSchema(db);
  const std::map<std::string, int64_t> image_ids = ImageIds(db);
  SqliteTransaction transaction(db);
  db.Exec("DELETE FROM cameras");
  SqliteStatement insert(
      db,
      "INSERT INTO cameras (camera_id, model, width, height, params, prior_focal_length) "
      "VALUES (?, ?, ?, ?, ?, 1)");
  for (size_t i = 0; i < cameras.size(); ++i) {
    const Camera pinhole = cameras[i].PinholePart();
    insert.Reset();
    insert.BindInt64(1, static_cast<int64_t>(i + 1));
    insert.BindInt64(2, static_cast<int64_t>(CameraModelId::kPinhole));
    insert.BindInt64(3, pinhole.width);
    insert.BindInt64(4, pinhole.height);
    insert.BindBlob(5, pinhole.params.data(), pinhole.params.size() * sizeof(double));
    insert.Step();
  }
  const bool image_columns = schema == ColmapPriorSchema::kImageColumns;
  const bool covariance = schema == ColmapPriorSchema::kPosePriorsWithCovariance;
  SqliteStatement update(
      db, image_columns
              ? "UPDATE images SET camera_id = ?, prior_qw = ?, prior_qx = ?, prior_qy = ?, "
                "prior_qz = ?, prior_tx = ?, prior_ty = ?, prior_tz = ? WHERE image_id = ?"
              : "UPDATE images SET camera_id = ? WHERE image_id = ?");
  std::optional<SqliteStatement> prior;
  if (!image_columns) {
    prior.emplace(db, covariance ? "INSERT OR REPLACE INTO pose_priors (image_id, position, "
                                   "coordinate_system, position_covariance) VALUES (?, ?, 1, ?)"
                                 : "INSERT OR REPLACE INTO pose_priors (image_id, position, "
                                   "coordinate_system) VALUES (?, ?, 1)");
  }
  double unknown_covariance[9];
  std::fill(std::begin(unknown_covariance), std::end(unknown_covariance),
            std::numeric_limits<double>::quiet_NaN());
  for (const ColmapInputImage& image : images) {
    const auto id = image_ids.find(image.name);
    if (id == image_ids.end()) {
      Fail(database.string(), ": COLMAP feature_extractor did not register image ", image.name);
    }
    const Eigen::Vector3d centre = ProjectionCenter(image.cam_from_world);
    const Eigen::Quaterniond& q = image.cam_from_world.rotation;
    update.Reset();
    update.BindInt64(1, image.camera_index + 1);
    if (image_columns) {
      const double values[7] = {q.w(), q.x(), q.y(), q.z(), centre.x(), centre.y(), centre.z()};
      for (int k = 0; k < 7; ++k) update.BindDouble(2 + k, values[k]);
      update.BindInt64(9, id->second);
      update.Step();
      continue;
    }
    update.BindInt64(2, id->second);
    update.Step();
    const double position[3] = {centre.x(), centre.y(), centre.z()};
    prior->Reset();
    prior->BindInt64(1, id->second);
    prior->BindBlob(2, position, sizeof(position));
    if (covariance) prior->BindBlob(3, unknown_covariance, sizeof(unknown_covariance));
    prior->Step();
  }
  transaction.Commit();
}

void SetColmapImageCameras(const fs::path& database,
                           const std::map<std::string, Camera>& camera_of_image) {
  SqliteConnection db(database);
  const std::map<std::string, int64_t> image_ids = ImageIds(db);
  struct Row {
    int64_t id, model, width, height;
    std::vector<double> params;
  };
  std::vector<Row> cameras;
  {
    SqliteStatement select(db, "SELECT camera_id, model, width, height, params FROM cameras");
    while (select.Step()) {
      Row row{select.ColumnInt64(0),
              select.ColumnInt64(1),
              select.ColumnInt64(2),
              select.ColumnInt64(3),
              {}};
      const std::string blob = select.ColumnBlob(4);
      row.params.resize(blob.size() / sizeof(double));
      std::copy(blob.begin(), blob.begin() + row.params.size() * sizeof(double),
                reinterpret_cast<char*>(row.params.data()));
      cameras.push_back(row);
    }
  }
  int64_t next_id = 1;
  for (const Row& row : cameras) next_id = std::max(next_id, row.id + 1);
  SqliteTransaction transaction(db);
  SqliteStatement update(db, "UPDATE images SET camera_id = ? WHERE image_id = ?");
  SqliteStatement insert(
      db,
      "INSERT INTO cameras (camera_id, model, width, height, params, prior_focal_length) "
      "VALUES (?, ?, ?, ?, ?, 1)");
  for (const auto& [name, camera] : camera_of_image) {
    const auto id = image_ids.find(name);
    Check(id != image_ids.end(), database.string(), ": no image ", name, " in the database");
    const Camera pinhole = camera.PinholePart();
    int64_t camera_id = -1;
    for (const Row& row : cameras) {
      if (row.model != static_cast<int64_t>(CameraModelId::kPinhole) ||
          row.width != pinhole.width || row.height != pinhole.height ||
          row.params.size() != pinhole.params.size())
        continue;
      bool same = true;
      for (size_t k = 0; k < row.params.size(); ++k)
        same = same &&
               std::abs(row.params[k] - pinhole.params[k]) <= 1e-9 * (1 + std::abs(row.params[k]));
      if (same) {
        camera_id = row.id;
        break;
      }
    }
    if (camera_id < 0) {
      camera_id = next_id++;
      insert.Reset();
      insert.BindInt64(1, camera_id);
      insert.BindInt64(2, static_cast<int64_t>(CameraModelId::kPinhole));
      insert.BindInt64(3, pinhole.width);
      insert.BindInt64(4, pinhole.height);
      insert.BindBlob(5, pinhole.params.data(), pinhole.params.size() * sizeof(double));
      insert.Step();
      cameras.push_back({camera_id, static_cast<int64_t>(CameraModelId::kPinhole), pinhole.width,
                         pinhole.height, pinhole.params});
    }
    update.Reset();
    update.BindInt64(1, camera_id);
    update.BindInt64(2, id->second);
    update.Step();
  }
  db.Exec("DELETE FROM cameras WHERE camera_id NOT IN (SELECT camera_id FROM images)");
  transaction.Commit();
}

ColmapFeatures ReadColmapFeatures(const fs::path& database, int64_t image_id) {
  SqliteConnection db(database);
  ColmapFeatures features;
  {
    SqliteStatement select(db, "SELECT rows, cols, data FROM keypoints WHERE image_id = ?");
    select.BindInt64(1, image_id);
    if (select.Step()) {
      const int64_t rows = select.ColumnInt64(0), cols = select.ColumnInt64(1);
      const std::string blob = select.ColumnBlob(2);
      Check(cols >= 2 && static_cast<int64_t>(blob.size()) == rows * cols * 4, database.string(),
            ": keypoints of image ", image_id, " are malformed");
      std::vector<float> values(static_cast<size_t>(rows * cols));
      std::copy(blob.begin(), blob.end(), reinterpret_cast<char*>(values.data()));
      features.xy.resize(static_cast<size_t>(rows));
      for (int64_t r = 0; r < rows; ++r)
        features.xy[r] = Eigen::Vector2d(values[r * cols], values[r * cols + 1]);
    }
  }
  SqliteStatement select(db, "SELECT rows, cols, data FROM descriptors WHERE image_id = ?");
  select.BindInt64(1, image_id);
  if (select.Step()) {
    const int64_t rows = select.ColumnInt64(0), cols = select.ColumnInt64(1);
    const std::string blob = select.ColumnBlob(2);
    Check(cols == 128 && static_cast<int64_t>(blob.size()) == rows * cols &&
              rows == static_cast<int64_t>(features.xy.size()),
          database.string(), ": descriptors of image ", image_id, " are malformed");
    features.descriptors.assign(blob.begin(), blob.end());
  }
  return features;
}

}  // namespace dnd

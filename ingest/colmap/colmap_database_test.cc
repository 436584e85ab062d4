#include "ingest/colmap/colmap_database.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <utility>
#include <vector>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// The tables as COLMAP 3.8 (image columns), 3.10 and 3.11 (pose_priors) create them.
const char* kCameras =
    "CREATE TABLE cameras (camera_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, model INTEGER "
    "NOT NULL, width INTEGER NOT NULL, height INTEGER NOT NULL, params BLOB, prior_focal_length "
    "INTEGER NOT NULL);";
const char* kImagesWithPriors =
    "CREATE TABLE images (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, name TEXT NOT "
    "NULL UNIQUE, camera_id INTEGER NOT NULL, prior_qw REAL, prior_qx REAL, prior_qy REAL, "
    "prior_qz REAL, prior_tx REAL, prior_ty REAL, prior_tz REAL);";
const char* kImagesPlain =
    "CREATE TABLE images (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, name TEXT NOT "
    "NULL UNIQUE, camera_id INTEGER NOT NULL);";
const char* kPosePriors310 =
    "CREATE TABLE pose_priors (image_id INTEGER PRIMARY KEY NOT NULL, position BLOB, "
    "coordinate_system INTEGER NOT NULL);";
const char* kPosePriors311 =
    "CREATE TABLE pose_priors (image_id INTEGER PRIMARY KEY NOT NULL, position BLOB, "
    "coordinate_system INTEGER NOT NULL, position_covariance BLOB);";

// Runs `sql` on the database at `path` (created when missing); returns sqlite3_exec's code.
int Exec(const fs::path& path, const std::string& sql) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr);
  sqlite3_close(db);
  return rc;
}

// A database with the given tables, camera 7 (COLMAP's guess) and images a.png, b.png.
fs::path MakeDatabase(const std::string& name, const std::string& tables) {
  const fs::path dir = fs::temp_directory_path() / "dnd_colmap_database_test";
  CreateDirectories(dir);
  const fs::path path = dir / (name + ".db");
  fs::remove(path);
  EXPECT_EQ(
      Exec(path, tables + "INSERT INTO cameras VALUES (7, 2, 64, 48, x'00', 0);"
                          "INSERT INTO images (image_id, name, camera_id) VALUES (3, 'a.png', 7);"
                          "INSERT INTO images (image_id, name, camera_id) VALUES (5, 'b.png', 7);"),
      SQLITE_OK);
  return path;
}

// The first row of one query, every column as text, blobs as their float64 values joined by
// ",", columns by "|".
std::string QueryRow(const fs::path& path, const std::string& sql) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* statement = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &statement, nullptr), SQLITE_OK) << sql;
  std::string row;
  if (statement && sqlite3_step(statement) == SQLITE_ROW) {
    for (int c = 0; c < sqlite3_column_count(statement); ++c) {
      if (c > 0) row += "|";
      const int type = sqlite3_column_type(statement, c);
      if (type == SQLITE_BLOB) {
        std::vector<double> values(sqlite3_column_bytes(statement, c) / sizeof(double));
        std::memcpy(values.data(), sqlite3_column_blob(statement, c),
                    values.size() * sizeof(double));
        for (size_t k = 0; k < values.size(); ++k)
          row += (k ? "," : "") + StrCat(values[k] + 0.0);  // -0 as 0
      } else if (type == SQLITE_NULL) {
        row += "NULL";
      } else {
        row += StrCat(sqlite3_column_double(statement, c));
      }
    }
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return row;
}

std::vector<Camera> TwoCameras() {
  return {Camera::Pinhole(640, 480, 500, 501, 320, 240),
          Camera::Pinhole(320, 240, 250, 250, 160, 120)};
}

// a.png on camera 1 with the identity rotation and centre (1, 2, 3); b.png on camera 2,
// rotated 180 degrees about z, with centre (0, 0, 2).
std::vector<ColmapInputImage> TwoImages() {
  ColmapInputImage a;
  a.name = "a.png";
  a.camera_index = 0;
  a.cam_from_world.translation = Eigen::Vector3d(-1, -2, -3);
  ColmapInputImage b;
  b.name = "b.png";
  b.camera_index = 1;
  b.cam_from_world.rotation = Eigen::Quaterniond(0, 0, 0, 1);
  b.cam_from_world.translation = Eigen::Vector3d(0, 0, -2);
  return {a, b};
}

void ExpectKnownCameras(const fs::path& path) {
  EXPECT_EQ(QueryRow(path, "SELECT COUNT(*) FROM cameras"), "2");
  EXPECT_EQ(QueryRow(path, "SELECT * FROM cameras WHERE camera_id = 1"),
            "1|1|640|480|500,501,320,240|1");
  EXPECT_EQ(QueryRow(path, "SELECT * FROM cameras WHERE camera_id = 2"),
            "2|1|320|240|250,250,160,120|1");
}

TEST(ColmapDatabase, ImageColumnSchemaGetsCamerasAndPriors) {
  const fs::path path = MakeDatabase("columns", std::string(kCameras) + kImagesWithPriors);
  EXPECT_EQ(DetectColmapPriorSchema(path), ColmapPriorSchema::kImageColumns);
  WriteColmapCamerasAndPriors(path, TwoCameras(), TwoImages());
  ExpectKnownCameras(path);
  const std::string columns =
      "camera_id, prior_qw, prior_qx, prior_qy, prior_qz, prior_tx, prior_ty, prior_tz";
  EXPECT_EQ(QueryRow(path, "SELECT " + columns + " FROM images WHERE image_id = 3"),
            "1|1|0|0|0|1|2|3");
  EXPECT_EQ(QueryRow(path, "SELECT " + columns + " FROM images WHERE image_id = 5"),
            "2|0|0|0|1|0|0|2");
}

TEST(ColmapDatabase, PosePriorTableSchemasGetCamerasAndPriors) {
  for (const bool with_covariance : {false, true}) {
    SCOPED_TRACE(with_covariance ? "COLMAP 3.11" : "COLMAP 3.10");
    const fs::path path =
        MakeDatabase("pose_priors", std::string(kCameras) + kImagesPlain +
                                        (with_covariance ? kPosePriors311 : kPosePriors310));
    EXPECT_EQ(DetectColmapPriorSchema(path), with_covariance
                                                 ? ColmapPriorSchema::kPosePriorsWithCovariance
                                                 : ColmapPriorSchema::kPosePriors);
    // Twice: the second run replaces the priors of the first.
    WriteColmapCamerasAndPriors(path, TwoCameras(), TwoImages());
    WriteColmapCamerasAndPriors(path, TwoCameras(), TwoImages());
    ExpectKnownCameras(path);
    EXPECT_EQ(QueryRow(path, "SELECT camera_id FROM images WHERE image_id = 3"), "1");
    EXPECT_EQ(QueryRow(path, "SELECT camera_id FROM images WHERE image_id = 5"), "2");
    EXPECT_EQ(QueryRow(path, "SELECT COUNT(*) FROM pose_priors"), "2");
    const std::string nan9 = "nan,nan,nan,nan,nan,nan,nan,nan,nan";
    const std::string columns = with_covariance ? "position, coordinate_system, position_covariance"
                                                : "position, coordinate_system";
    EXPECT_EQ(QueryRow(path, "SELECT " + columns + " FROM pose_priors WHERE image_id = 3"),
              with_covariance ? "1,2,3|1|" + nan9 : "1,2,3|1");
    EXPECT_EQ(QueryRow(path, "SELECT " + columns + " FROM pose_priors WHERE image_id = 5"),
              with_covariance ? "0,0,2|1|" + nan9 : "0,0,2|1");
  }
}

TEST(ColmapDatabase, TheDatabaseOfTheInstalledColmapIsWritable) {
  const fs::path path = fs::temp_directory_path() / "dnd_colmap_database_test" / "colmap.db";
  CreateDirectories(path.parent_path());
  fs::remove(path);
  if (std::system(("colmap database_creator --database_path " + path.string() + " > /dev/null 2>&1")
                      .c_str()) != 0) {
    GTEST_SKIP() << "no COLMAP on this machine";
  }
  ASSERT_EQ(Exec(path,
                 "INSERT INTO cameras (camera_id, model, width, height, params, "
                 "prior_focal_length) VALUES (7, 2, 64, 48, x'00', 0);"
                 "INSERT INTO images (image_id, name, camera_id) VALUES (3, 'a.png', 7);"
                 "INSERT INTO images (image_id, name, camera_id) VALUES (5, 'b.png', 7);"),
            SQLITE_OK);
  DetectColmapPriorSchema(path);  // throws on a schema this driver cannot write
  WriteColmapCamerasAndPriors(path, TwoCameras(), TwoImages());
  ExpectKnownCameras(path);
  EXPECT_EQ(QueryRow(path, "SELECT camera_id FROM images WHERE image_id = 5"), "2");
}

TEST(ColmapDatabase, AFailureRollsBackAndLeavesTheDatabaseUnlocked) {
  for (const bool image_columns : {true, false}) {
    const fs::path path = MakeDatabase(
        "rollback",
        std::string(kCameras) +
            (image_columns ? kImagesWithPriors : std::string(kImagesPlain) + kPosePriors311));
    std::vector<ColmapInputImage> images = TwoImages();
    images[1].name = "missing.png";  // fails after the cameras were replaced and a.png updated
    try {
      WriteColmapCamerasAndPriors(path, TwoCameras(), images);
      ADD_FAILURE() << "expected an error";
    } catch (const Error& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find(path.string()), std::string::npos) << message;
      EXPECT_NE(message.find("missing.png"), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
    // Nothing changed, and another connection can take the write lock at once.
    EXPECT_EQ(QueryRow(path, "SELECT camera_id, width FROM cameras"), "7|64");
    EXPECT_EQ(QueryRow(path, "SELECT camera_id FROM images WHERE image_id = 3"), "7");
    if (!image_columns) {
      EXPECT_EQ(QueryRow(path, "SELECT COUNT(*) FROM pose_priors"), "0");
    }
    EXPECT_EQ(Exec(path, "BEGIN EXCLUSIVE; COMMIT;"), SQLITE_OK);
  }
}

TEST(ColmapDatabase, UnknownSchemasGiveOneLineErrors) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"no_images", kCameras},
      {"no_priors", std::string(kCameras) + kImagesPlain},
      {"rigs",
       std::string(kCameras) + kImagesPlain +
           "CREATE TABLE pose_priors (pose_prior_id INTEGER PRIMARY KEY NOT NULL, corr_data_id "
           "INTEGER NOT NULL, corr_sensor_id INTEGER NOT NULL, corr_sensor_type INTEGER NOT "
           "NULL, position BLOB, position_covariance BLOB, gravity BLOB, coordinate_system "
           "INTEGER NOT NULL);"}};
  for (const auto& [name, tables] : cases) {
    const fs::path dir = fs::temp_directory_path() / "dnd_colmap_database_test";
    CreateDirectories(dir);
    const fs::path path = dir / (name + ".db");
    fs::remove(path);
    ASSERT_EQ(Exec(path, tables), SQLITE_OK) << name;
    try {
      WriteColmapCamerasAndPriors(path, TwoCameras(), TwoImages());
      ADD_FAILURE() << name << ": expected an error";
    } catch (const Error& error) {
      const std::string message = error.what();
      EXPECT_EQ(message.rfind(path.string(), 0), 0u) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
    EXPECT_EQ(Exec(path, "BEGIN EXCLUSIVE; COMMIT;"), SQLITE_OK) << name;
  }
  EXPECT_THROW(DetectColmapPriorSchema("/nonexistent/database.db"), Error);
}

}  // namespace
}  // namespace dnd

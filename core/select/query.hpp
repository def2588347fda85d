#pragma once
// The database query (seed 002, Sec. 5.3): a vertex of any mesh is retrieved iff its descriptor
// lies inside the ellipsoid (q < 1). Retrieved vertices form connected regions, ranked.
#include <memory>
#include <vector>

#include "core/select/ellipsoid.hpp"
#include "core/semantic/database.hpp"

namespace graft::select {

struct Region {
  std::vector<int> vertices;  // sorted
  double area = 0.0;          // sum of vertex areas (a third of incident faces)
  double mean_q = 0.0;        // how deep inside the ellipsoid, 0 = at its center
};

struct MeshResult {
  int entry = -1;               // index into Database::entries()
  int vertex_count = 0;
  std::vector<int> selected;    // every retrieved vertex, sorted
  std::vector<Region> regions;  // connected components of `selected`, largest first
  bool rejected = false;        // skipped by the bounding-box test (nothing inside)
};

// What a label the target mesh lacks means for a query (a FourLeg without a tail, a Human
// ellipsoid queried over an Airplane). Unreachable values (a component the label is not on) are
// always "far": that vertex is nowhere near the label.
enum class AbsentLabel {
  Skip,  // the dimension is left out of q for that mesh (the author's code), but a mesh that
         // has none of the ellipsoid's constrained labels retrieves nothing (the author's code
         // would retrieve all of it: q = 0 everywhere)
  Far,   // the distance is the mesh's largest finite normalized distance: as far as anything gets
};
// The default, chosen by the retrieval evaluation (docs/RETRIEVAL.md).
inline constexpr AbsentLabel kDefaultAbsent = AbsentLabel::Skip;
const char* to_string(AbsentLabel a);
AbsentLabel parse_absent(const std::string& name);  // "skip" | "far"; throws InputError

// Every labeled mesh of a database prepared for fast queries: descriptors laid out in the
// database's label space and normalized once, with their bounding boxes for the cheap per-mesh
// rejection, and vertex areas for the regions.
class QueryIndex {
 public:
  QueryIndex(const semantic::Database& db, semantic::Normalization normalization = semantic::kDefaultNormalization,
             AbsentLabel absent = kDefaultAbsent);

  // Throws InputError if the database holds no labeled mesh.
  std::vector<MeshResult> query(const Ellipsoid& ellipsoid, bool with_regions = true) const;
  // Retrieved vertices of one entry (no regions), for evaluation loops.
  std::vector<int> query_entry(const Ellipsoid& ellipsoid, int entry) const;

  // The normalized, aligned descriptor of an entry (vertices x label space).
  const Eigen::MatrixXd& descriptor(int entry) const;
  const std::vector<double>& vertex_areas(int entry) const;
  const semantic::Database& database() const { return db_; }
  semantic::Normalization normalization() const { return normalization_; }
  AbsentLabel absent() const { return absent_; }
  int dims() const { return static_cast<int>(db_.label_space().size()); }

 private:
  struct Prepared {
    int entry = -1;
    Eigen::MatrixXd descriptor;  // +inf where absent or unreachable (what a fit on this mesh sees)
    Eigen::MatrixXf values;      // the same, infinities replaced by the mesh's "far" value: what queries scan
    std::vector<char> present;   // per dimension: the mesh has the label
    Eigen::VectorXd lo, hi;      // per-dimension range of `values`
    std::vector<double> areas;
  };
  // The dimensions a query on `p` scans, with their centers and 1/a^2, as floats.
  struct Terms {
    std::vector<int> dims;
    std::vector<float> center, inv2;
  };
  Terms terms(const Prepared& p, const Ellipsoid& e) const;
  bool may_intersect(const Prepared& p, const Terms& t) const;
  std::vector<int> inside(const Prepared& p, const Terms& t) const;
  double q_of(const Prepared& p, const Terms& t, int v) const;

  const semantic::Database& db_;
  semantic::Normalization normalization_;
  AbsentLabel absent_;
  std::vector<Prepared> prepared_;
  std::vector<int> slot_of_entry_;
};

}  // namespace graft::select

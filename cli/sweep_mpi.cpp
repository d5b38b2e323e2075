// natmo sweep's MPI layer: see sweep_mpi.hpp.
#include "sweep_mpi.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#ifdef NATMO_HAVE_MPI
#include <mpi.h>
#endif

namespace natmo::cli {
namespace {

class Writer {
 public:
  template <class T>
  void put(const T& value) {
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void put_vector(const Eigen::VectorXd& v) {
    put<std::int64_t>(v.size());
    bytes_.append(reinterpret_cast<const char*>(v.data()),
                  sizeof(double) * static_cast<std::size_t>(v.size()));
  }
  void put_string(const std::string& s) {
    put<std::int64_t>(static_cast<std::int64_t>(s.size()));
    bytes_ += s;
  }
  std::string bytes_;
};

class Reader {
 public:
  explicit Reader(const std::string& bytes) : bytes_(bytes) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T value;
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  Eigen::VectorXd get_vector() {
    const auto n = get<std::int64_t>();
    need(sizeof(double) * static_cast<std::size_t>(n));
    Eigen::VectorXd v(n);
    // An empty vector's data() is null, which memcpy may not be given.
    if (n > 0) {
      std::memcpy(v.data(), bytes_.data() + at_,
                  sizeof(double) * static_cast<std::size_t>(n));
    }
    at_ += sizeof(double) * static_cast<std::size_t>(n);
    return v;
  }
  std::string get_string() {
    const auto n = static_cast<std::size_t>(get<std::int64_t>());
    need(n);
    std::string s = bytes_.substr(at_, n);
    at_ += n;
    return s;
  }
  bool done() const { return at_ == bytes_.size(); }

 private:
  void need(std::size_t n) const {
    if (at_ + n > bytes_.size())
      throw std::runtime_error("sweep records: truncated message");
  }
  const std::string& bytes_;
  std::size_t at_ = 0;
};

}  // namespace

bool mpi_built() {
#ifdef NATMO_HAVE_MPI
  return true;
#else
  return false;
#endif
}

bool launched_by_mpi() {
  for (const char* name :
       {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"})
    if (std::getenv(name) != nullptr) return true;
  return false;
}

std::string serialize_records(const std::vector<SweepRecord>& records) {
  Writer w;
  for (const SweepRecord& r : records) {
    w.put<std::int32_t>(r.cell);
    w.put<std::int64_t>(r.index);
    w.put_vector(r.draw.start);
    w.put_vector(r.draw.velocity);
    w.put<std::uint8_t>(r.draw.target.has_value());
    if (r.draw.target) w.put_vector(*r.draw.target);
    w.put<std::int32_t>(r.draw.redraws);
    w.put<std::uint8_t>(r.draw.clear);
    w.put<std::int32_t>(static_cast<std::int32_t>(r.outcome));
    w.put<std::int32_t>(static_cast<std::int32_t>(r.status));
    w.put<double>(r.end_time);
    w.put<std::uint8_t>(r.time_to_goal.has_value());
    w.put<double>(r.time_to_goal.value_or(0.0));
    w.put_vector(r.final_q);
    w.put_vector(r.final_point);
    w.put<double>(r.final_error);
    w.put<std::uint8_t>(r.beyond_limits);
    w.put_string(r.error);
  }
  return w.bytes_;
}

std::vector<SweepRecord> deserialize_records(const std::string& bytes) {
  Reader in(bytes);
  std::vector<SweepRecord> records;
  while (!in.done()) {
    SweepRecord r;
    r.cell = in.get<std::int32_t>();
    r.index = in.get<std::int64_t>();
    r.draw.start = in.get_vector();
    r.draw.velocity = in.get_vector();
    if (in.get<std::uint8_t>())
      r.draw.target = Eigen::Vector3d(in.get_vector());
    r.draw.redraws = in.get<std::int32_t>();
    r.draw.clear = in.get<std::uint8_t>() != 0;
    r.outcome = static_cast<SweepOutcome>(in.get<std::int32_t>());
    r.status = static_cast<RunStatus>(in.get<std::int32_t>());
    r.end_time = in.get<double>();
    const bool converged = in.get<std::uint8_t>() != 0;
    const double time = in.get<double>();
    if (converged) r.time_to_goal = time;
    r.final_q = in.get_vector();
    r.final_point = Eigen::Vector3d(in.get_vector());
    r.final_error = in.get<double>();
    r.beyond_limits = in.get<std::uint8_t>() != 0;
    r.error = in.get_string();
    records.push_back(std::move(r));
  }
  return records;
}

#ifdef NATMO_HAVE_MPI

MpiWorld::MpiWorld() {
  if (!launched_by_mpi()) return;
  int already = 0;
  MPI_Initialized(&already);
  if (!already) {
    MPI_Init(nullptr, nullptr);
    initialised_ = true;
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiWorld::~MpiWorld() {
  if (initialised_) MPI_Finalize();
}

std::vector<SweepRecord> MpiWorld::gather(
    const std::vector<SweepRecord>& local) const {
  if (size_ == 1) return local;
  const std::string bytes = serialize_records(local);
  // Sizes first (as long long: a big sweep passes 2^31 bytes in total).
  long long mine = static_cast<long long>(bytes.size());
  std::vector<long long> sizes(static_cast<std::size_t>(size_));
  MPI_Gather(&mine, 1, MPI_LONG_LONG, sizes.data(), 1, MPI_LONG_LONG, 0,
             MPI_COMM_WORLD);
  std::vector<SweepRecord> all;
  if (rank_ != 0) {
    // In pieces below 2^31 bytes each.
    constexpr long long kPiece = 1LL << 30;
    for (long long at = 0; at < mine; at += kPiece)
      MPI_Send(bytes.data() + at, static_cast<int>(std::min(kPiece, mine - at)),
               MPI_CHAR, 0, 1, MPI_COMM_WORLD);
    return all;
  }
  all = local;
  for (int r = 1; r < size_; ++r) {
    std::string in(static_cast<std::size_t>(sizes[static_cast<std::size_t>(r)]),
                   '\0');
    constexpr long long kPiece = 1LL << 30;
    const long long total = sizes[static_cast<std::size_t>(r)];
    for (long long at = 0; at < total; at += kPiece)
      MPI_Recv(in.data() + at, static_cast<int>(std::min(kPiece, total - at)),
               MPI_CHAR, r, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    std::vector<SweepRecord> theirs = deserialize_records(in);
    all.insert(all.end(), std::make_move_iterator(theirs.begin()),
               std::make_move_iterator(theirs.end()));
  }
  return all;
}

void MpiWorld::broadcast(std::vector<int>& values) const {
  if (size_ == 1) return;
  int n = static_cast<int>(values.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, MPI_COMM_WORLD);
  values.resize(static_cast<std::size_t>(n));
  if (n > 0) MPI_Bcast(values.data(), n, MPI_INT, 0, MPI_COMM_WORLD);
}

#else

MpiWorld::MpiWorld() = default;
MpiWorld::~MpiWorld() = default;
std::vector<SweepRecord> MpiWorld::gather(
    const std::vector<SweepRecord>& local) const {
  return local;
}
void MpiWorld::broadcast(std::vector<int>&) const {}

#endif

}  // namespace natmo::cli

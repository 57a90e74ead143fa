// The one reader and the one atomic writer of text files (core/text_io.h), on what issue 23's
// fault-injection campaign found: a FIFO read or written blocked forever, a device node or a link
// given as an output became a regular file, a missing folder was created silently, a full disk
// left a partial file, and a byte that is not UTF-8 made the JSON written invalid.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "bacsim/core/text_io.h"
#include "common/message_of.h"

namespace bacsim::core {
namespace {

namespace fs = std::filesystem;
using testutil::MessageOf;

class TextIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("bacsim_test_text_io_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  static std::string Slurp(const std::string& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  // Names in the folder: a temporary left behind shows here.
  int Entries() const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) n += e.path().empty() ? 0 : 1;
    return n;
  }
  fs::path dir_;
};

TEST_F(TextIoTest, AFifoIsRefusedNamedAndNeitherReadNorWrittenThrough) {
  const std::string fifo = P("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  // Both return at once (stat before open); the old code blocked in open().
  EXPECT_EQ(MessageOf([&] { ReadTextFile(fifo); }), fifo + ": not a regular file (a FIFO)");
  EXPECT_EQ(MessageOf([&] { WriteAtomically(fifo, "x\n"); }),
            fifo + ": not a regular file (a FIFO); bacsim writes only regular files");
  struct stat st {};
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode)) << "the FIFO was replaced";
  EXPECT_EQ(Entries(), 1) << "no temporary beside it";
}

TEST_F(TextIoTest, ADeviceNodeIsNotReplaced) {
  // /dev/null: a character device any user may write; the old rename would have replaced it.
  EXPECT_EQ(MessageOf([] { CheckOutputFile("/dev/null"); }),
            "/dev/null: not a regular file (a character device); bacsim writes only regular files");
  EXPECT_EQ(MessageOf([] { ReadTextFile("/dev/zero"); }), "/dev/zero: not a regular file (a character device)");
  EXPECT_EQ(MessageOf([&] { WriteAtomically(dir_.string(), "x"); }),
            dir_.string() + ": not a regular file (a folder); bacsim writes only regular files");
}

TEST_F(TextIoTest, ASymbolicLinkIsRefusedAndLeftAlone) {
  const std::string target = P("target.txt"), link = P("link.txt");
  std::ofstream(target) << "mine\n";
  fs::create_symlink(target, link);
  EXPECT_NE(MessageOf([&] { WriteAtomically(link, "new\n"); }).find(link + ": is a symbolic link"), std::string::npos);
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(Slurp(target), "mine\n");
  // Reading follows links: an input may be one.
  EXPECT_EQ(ReadTextFile(link), "mine\n");
}

TEST_F(TextIoTest, AMissingFolderIsRefusedUnlessTheCallerCreatesIt) {
  const std::string file = P("no/such/dir/c.yaml");
  EXPECT_EQ(MessageOf([&] { WriteAtomically(file, "x\n"); }),
            file + ": the folder " + P("no/such/dir") + " does not exist (it is not created for this file)");
  EXPECT_FALSE(fs::exists(P("no")));
  WriteAtomically(file, "x\n", Parent::kCreate);
  EXPECT_EQ(Slurp(file), "x\n");
  // An output folder that is a file is refused, named.
  std::ofstream(P("plain")) << "x";
  EXPECT_EQ(MessageOf([&] { MakeOutputFolder(P("plain")); }),
            "output folder " + P("plain") + ": exists and is not a folder (a regular file)");
  EXPECT_NE(MessageOf([&] { WriteAtomically(P("plain/f.txt"), "x", Parent::kCreate); }).find("is not a folder"),
            std::string::npos);
}

TEST_F(TextIoTest, AnUncommittedOrFailedFileLeavesTheOldOneAndNoTemporary) {
  const std::string file = P("out.csv");
  std::ofstream(file) << "old\n";
  {
    AtomicFile f(file);
    f.Write("half a ");
  }  // no Commit: an exception on the way, say
  EXPECT_EQ(Slurp(file), "old\n");
  EXPECT_EQ(Entries(), 1);
  // A full disk, by a file size limit (no root, no tmpfs needed): the write fails with EFBIG.
  struct rlimit old {};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  void (*old_handler)(int) = ::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const std::string msg = MessageOf([&] {
    AtomicFile f(file);
    f.Write(std::string(3 << 20, 'x'));  // beyond the buffer: written, and refused
    f.Commit();
  });
  ::setrlimit(RLIMIT_FSIZE, &old);
  ::signal(SIGXFSZ, old_handler);
  EXPECT_NE(msg.find(file + ": write failed: File too large"), std::string::npos) << msg;
  EXPECT_EQ(Slurp(file), "old\n");
  EXPECT_EQ(Entries(), 1) << "the temporary is removed";
  AtomicFile f(file);
  f.Write("new\n");
  f.Commit();
  EXPECT_EQ(Slurp(file), "new\n");
  EXPECT_EQ(Entries(), 1);
}

TEST_F(TextIoTest, InvalidUtf8IsFound) {
  EXPECT_EQ(InvalidUtf8At("plain"), std::string::npos);
  EXPECT_EQ(InvalidUtf8At("gr\xc3\xbc\xc3\x9f"
                          "e \xe2\x86\x92 \xf0\x9f\x99\x82"),
            std::string::npos);
  EXPECT_EQ(InvalidUtf8At("t\xff\xfe"), 1u);
  EXPECT_EQ(InvalidUtf8At("\xc0\xaf"), 0u);        // overlong '/'
  EXPECT_EQ(InvalidUtf8At("ab\xed\xa0\x80"), 2u);  // a surrogate
  EXPECT_EQ(InvalidUtf8At("x\xe2\x86"), 1u);       // cut short
  EXPECT_EQ(Utf8Length("a\xc3\xbc", 1), 2u);
  EXPECT_EQ(Utf8Length("\xf0\x9f\x99\x82", 0), 4u);
  EXPECT_EQ(Utf8Length("\xf0\x9f\x99", 0), 0u);  // cut short
}

}  // namespace
}  // namespace bacsim::core

// Atomic output (io/atomic_file.hpp): the checked write on a full device, and OutputTransaction,
// which puts a command's outputs in place together or not at all.
#include "io_test_util.hpp"
#include "support/support.hpp"
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/errors.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <unistd.h>

using namespace vcnav;
using namespace vcnav::io;
using vcnav::test::TempDir;
namespace fs = std::filesystem;

TEST(AtomicFile, WriteAllReportsAFullDevice) {
    // Linux's /dev/full fails every write with ENOSPC, as a full disk does.
    const int fd = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
    if (fd < 0) GTEST_SKIP() << "/dev/full is not available";
    const std::string bytes(100000, 'x');
    try {
        writeAllOrThrow(fd, bytes, "out.png");
        ADD_FAILURE() << "a write to /dev/full did not fail";
    } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find("cannot write out.png: No space left on device"), std::string::npos)
            << e.what();
    }
    ::close(fd);
}

TEST(AtomicFile, FailedWriteKeepsTheOldFileAndLeavesNoTemporary) {
    TempDir dir;
    test::spit(dir / "a.json", "old");
    {
        const test::FileSizeLimit limit(1000);
        EXPECT_THROW(writeFileAtomic(dir / "a.json", std::string(5000, 'n')), FileError);
    }
    EXPECT_EQ(test::slurp(dir / "a.json"), "old");
    EXPECT_EQ(test::folderEntries(dir.path()), std::vector<std::string>{"a.json"});
}

TEST(OutputTransaction, NothingChangesUntilCommit) {
    TempDir dir;
    test::spit(dir / "a.txt", "old a");
    OutputTransaction tx;
    const fs::path a = tx.stageFile(dir / "a.txt"), b = tx.stageFile(dir / "b.txt");
    writeFileAtomic(a, "new a");
    writeFileAtomic(b, "new b");
    EXPECT_EQ(test::slurp(dir / "a.txt"), "old a");
    EXPECT_FALSE(fs::exists(dir / "b.txt"));
    tx.commit();
    EXPECT_EQ(test::slurp(dir / "a.txt"), "new a");
    EXPECT_EQ(test::slurp(dir / "b.txt"), "new b");
    EXPECT_EQ(test::folderEntries(dir.path()), (std::vector<std::string>{"a.txt", "b.txt"}));
}

TEST(OutputTransaction, AFailureLeavesEveryTargetAsItWas) {
    TempDir dir;
    test::spit(dir / "a.txt", "old a");
    test::spit(dir / "b.txt", "old b");
    try {
        OutputTransaction tx;
        const fs::path newFolder = tx.stageFolder(dir / "series");
        const fs::path a = tx.stageFile(dir / "a.txt"), b = tx.stageFile(dir / "b.txt");
        const fs::path inFolder = tx.stageFile(dir / "series" / "s1");
        tx.write([&] {
            writeFileAtomic(inFolder, "slice");
            writeFileAtomic(a, "new a");
            const test::FileSizeLimit limit(100); // the disk fills before b is written
            writeFileAtomic(b, std::string(1000, 'b'));
        });
        ADD_FAILURE() << "the failing write did not throw";
    } catch (const FileError& e) {
        // The message names the target, not the temporary name it was written to.
        EXPECT_NE(std::string(e.what()).find("cannot write " + (dir / "b.txt").string() + ":"), std::string::npos)
            << e.what();
    }
    EXPECT_EQ(test::slurp(dir / "a.txt"), "old a");
    EXPECT_EQ(test::slurp(dir / "b.txt"), "old b");
    EXPECT_EQ(test::folderEntries(dir.path()), (std::vector<std::string>{"a.txt", "b.txt"}));
}

TEST(OutputTransaction, FolderIsRenamedWholeIntoANewOrEmptyPlace) {
    TempDir dir;
    fs::create_directory(dir / "empty");
    fs::create_directory(dir / "full");
    test::spit(dir / "full" / "x", "x");
    OutputTransaction tx;
    (void)tx.stageFolder(dir / "new");
    const fs::path e = tx.stageFolder(dir / "empty");
    EXPECT_THROW((void)tx.stageFolder(dir / "full"), FileError);
    EXPECT_THROW((void)tx.stageFolder(dir / "full" / "x"), FileError); // a file
    EXPECT_THROW((void)tx.stageFolder(dir / "no" / "such"), FileError);
    writeFileAtomic(tx.stageFile(dir / "new" / "f"), "f");
    writeFileAtomic(e / "g", "g");
    EXPECT_FALSE(fs::exists(dir / "new"));
    tx.commit();
    EXPECT_EQ(test::slurp(dir / "new" / "f"), "f");
    EXPECT_EQ(test::slurp(dir / "empty" / "g"), "g");
    EXPECT_EQ(test::folderEntries(dir.path()), (std::vector<std::string>{"empty", "full", "new"}));
}

TEST(OutputTransaction, OutputFolderKeepsItsOtherFiles) {
    TempDir dir;
    fs::create_directory(dir / "out");
    test::spit(dir / "out" / "mine.txt", "mine");
    test::spit(dir / "out" / "lumen.mha", "old");
    OutputTransaction tx;
    tx.stageOutputFolder(dir / "out");
    tx.stageOutputFolder(dir / "fresh");
    writeFileAtomic(tx.stageFile(dir / "out" / "lumen.mha"), "new");
    writeFileAtomic(tx.stageFile(dir / "fresh" / "lumen.mha"), "fresh");
    EXPECT_EQ(test::slurp(dir / "out" / "lumen.mha"), "old");
    tx.commit();
    EXPECT_EQ(test::folderEntries(dir / "out"), (std::vector<std::string>{"lumen.mha", "mine.txt"}));
    EXPECT_EQ(test::slurp(dir / "out" / "lumen.mha"), "new");
    EXPECT_EQ(test::slurp(dir / "fresh" / "lumen.mha"), "fresh");
}

TEST(OutputTransaction, RefusesTwoOutputsWithOnePath) {
    TempDir dir;
    OutputTransaction tx;
    (void)tx.stageFile(dir / "x.png", "-o");
    const fs::path cwd = fs::current_path();
    fs::current_path(dir.path());
    try {
        (void)tx.stageFile("./x.png", "--depth-out");
        ADD_FAILURE() << "./x.png was accepted beside " << (dir / "x.png");
    } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find("--depth-out ./x.png: the same file as -o"), std::string::npos) << e.what();
    }
    EXPECT_THROW((void)tx.stageFile(dir / "sub" / ".." / "x.png"), FileError);
    EXPECT_THROW((void)tx.stageFolder("x.png"), FileError);
    fs::current_path(cwd);
    EXPECT_THROW((void)tx.stageFile(dir / "nope" / "y.png"), FileError); // folder does not exist
    EXPECT_THROW((void)tx.stageFile(dir.path()), FileError);            // a folder
}

// qdstar storage (private to server/storage): the job store's schema, as versioned migrations
// kept in PRAGMA user_version, and the upgrade of a file to the latest version when it is opened.
#pragma once
#include <string>

struct sqlite3;

namespace qdstar::storage::migrations {

/// The latest schema version this build writes.
int latest_version();

/// PRAGMA user_version of the open database (0 for a new file).
int file_version(sqlite3* db, const std::string& op);

/// Migrate the open database `name` to latest_version(), one transaction per version. A file
/// already up to date takes no write lock. Throws StoreError(kInternal) when the file's version is
/// newer than this build knows (or negative), or a migration fails.
void upgrade(sqlite3* db, const std::string& name);

}  // namespace qdstar::storage::migrations

// Tab-separated tables with a header row (the manifests).
#ifndef HDP_TOOLS_TSV_HPP
#define HDP_TOOLS_TSV_HPP

#include <string>
#include <vector>

struct tsv {
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
    // Column index of name, or -1.
    int column(const std::string &name) const;
};

// Reads path ('#' lines are comments); "" or an error naming the file and line.
std::string read_tsv(const std::string &path, tsv &out);

// The directory part of a path ("." when none), to resolve relative paths.
std::string dir_of(const std::string &path);

#endif

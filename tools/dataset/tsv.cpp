#include "tsv.hpp"

#include <fstream>
#include <sstream>

namespace {
std::vector<std::string> split_tabs(const std::string &line)
{
    std::vector<std::string> out;
    std::string cell;
    std::istringstream in(line);
    while (std::getline(in, cell, '\t'))
        out.push_back(cell);
    if (!line.empty() && line.back() == '\t')
        out.emplace_back();
    return out;
}
} // namespace

int tsv::column(const std::string &name) const
{
    for (size_t i = 0; i < header.size(); i++)
        if (header[i] == name)
            return int(i);
    return -1;
}

std::string read_tsv(const std::string &path, tsv &out)
{
    std::ifstream f(path);
    if (!f)
        return path + ": cannot open";
    std::string line;
    for (size_t no = 1; std::getline(f, line); no++) {
        if (!line.empty() && line.back() == '\r')
            line.pop_back();
        if (line.empty() || line[0] == '#')
            continue;
        std::vector<std::string> cells = split_tabs(line);
        if (out.header.empty()) {
            out.header = cells;
            continue;
        }
        if (cells.size() != out.header.size())
            return path + ":" + std::to_string(no) + ": " + std::to_string(cells.size()) + " columns, header has " +
                   std::to_string(out.header.size());
        out.rows.push_back(cells);
    }
    if (out.header.empty())
        return path + ": empty table";
    return "";
}

std::string dir_of(const std::string &path)
{
    size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? "." : path.substr(0, slash);
}

// Sweet Home 3D furniture archives (.sh3f: zip + PluginFurnitureCatalog.properties)
// and the class mapping table.
#ifndef HDP_TOOLS_CATALOG_HPP
#define HDP_TOOLS_CATALOG_HPP

#include <array>
#include <map>
#include <string>
#include <vector>

// The shared geometry of the dataset builder and the sim.
namespace hdp_geometry {

struct model_entry {
    std::string archive;  // path of the .sh3f file
    std::string id;       // the catalogue's id#N
    std::string name;     // name#N, e.g. "Oak chair"
    std::string model;    // model#N: the OBJ inside the archive, without the leading '/'
    std::string creator;  // creator#N
    std::string licence;  // the archive's licence
    double size_m[3] = {0, 0, 0}; // width, depth, height (x, y, z up), metres
    std::array<double, 9> rotation{{1, 0, 0, 0, 1, 0, 0, 0, 1}}; // modelRotation#N, row-major
    bool door_or_window = false;
};

// Reads every model of one archive; "" or an error naming the archive.
std::string read_catalog(const std::string &archive, std::vector<model_entry> &out);

// Reads one file of an archive into text; "" or an error.
std::string read_archive_file(const std::string &archive, const std::string &name, std::string &text);

// The mapping table (tools/dataset/classes.tsv): exact names first, then head nouns.
struct class_map {
    std::map<std::string, std::string> by_name, by_noun; // lower-case key -> class, "-" = dropped
    // The class of a model name, or "" when it is dropped or unmapped.
    std::string classify(const std::string &name) const;
};

std::string read_class_map(const std::string &path, class_map &out);

} // namespace hdp_geometry

#endif

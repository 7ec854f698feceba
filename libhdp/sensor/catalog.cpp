// Java .properties parsing and zip access through libzip.
#include "catalog.hpp"

#include <zip.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>

namespace hdp_geometry {

namespace {

void append_utf8(std::string &s, unsigned cp)
{
    if (cp < 0x80) {
        s += char(cp);
    } else if (cp < 0x800) {
        s += char(0xC0 | (cp >> 6));
        s += char(0x80 | (cp & 0x3F));
    } else {
        s += char(0xE0 | (cp >> 12));
        s += char(0x80 | ((cp >> 6) & 0x3F));
        s += char(0x80 | (cp & 0x3F));
    }
}

// A .properties value: ISO-8859-1 bytes with backslash escapes, to UTF-8.
std::string unescape(const std::string &v)
{
    std::string s;
    for (size_t i = 0; i < v.size(); i++) {
        unsigned char c = static_cast<unsigned char>(v[i]);
        if (c == '\\' && i + 1 < v.size()) {
            char e = v[++i];
            if (e == 'u' && i + 4 < v.size()) {
                append_utf8(s, unsigned(std::strtoul(v.substr(i + 1, 4).c_str(), nullptr, 16)));
                i += 4;
            } else {
                s += e == 't' ? '\t' : e == 'n' ? '\n' : e;
            }
        } else {
            append_utf8(s, c);
        }
    }
    return s;
}

std::string trim(const std::string &s)
{
    size_t a = s.find_first_not_of(" \t\r\f"), b = s.find_last_not_of(" \t\r\f");
    return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::map<std::string, std::string> parse_properties(const std::string &text)
{
    std::map<std::string, std::string> kv;
    std::istringstream in(text);
    std::string line, logical;
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r')
            line.pop_back();
        logical += logical.empty() ? trim(line) : trim(line);
        if (!logical.empty() && logical.back() == '\\') { // continuation
            logical.pop_back();
            continue;
        }
        if (!logical.empty() && logical[0] != '#' && logical[0] != '!') {
            size_t eq = logical.find_first_of("=:");
            if (eq != std::string::npos)
                kv[trim(logical.substr(0, eq))] = unescape(trim(logical.substr(eq + 1)));
        }
        logical.clear();
    }
    return kv;
}

model_entry make_entry(const std::map<std::string, std::string> &kv, const std::string &n, const std::string &archive,
                       const std::string &licence)
{
    auto get = [&](const char *key) {
        auto it = kv.find(std::string(key) + "#" + n);
        return it == kv.end() ? std::string() : it->second;
    };
    model_entry e;
    e.archive = archive;
    e.id = get("id");
    e.name = get("name");
    e.model = get("model");
    if (!e.model.empty() && e.model[0] == '/')
        e.model.erase(0, 1);
    e.creator = get("creator");
    e.licence = licence;
    // Sweet Home 3D sizes are centimetres: width x, depth y, height z (up).
    e.size_m[0] = std::atof(get("width").c_str()) / 100.0;
    e.size_m[1] = std::atof(get("depth").c_str()) / 100.0;
    e.size_m[2] = std::atof(get("height").c_str()) / 100.0;
    std::istringstream rot(get("modelRotation"));
    std::array<double, 9> r;
    size_t k = 0;
    while (k < 9 && rot >> r[k])
        k++;
    if (k == 9)
        e.rotation = r;
    e.door_or_window = get("doorOrWindow") == "true";
    return e;
}

std::string lower(std::string s)
{
    for (char &c : s)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

} // namespace

std::string read_archive_file(const std::string &archive, const std::string &name, std::string &text)
{
    int err = 0;
    std::unique_ptr<zip_t, int (*)(zip_t *)> z(zip_open(archive.c_str(), ZIP_RDONLY, &err), zip_close);
    if (!z)
        return archive + ": cannot open as a zip archive";
    zip_stat_t st;
    if (zip_stat(z.get(), name.c_str(), 0, &st) != 0 || !(st.valid & ZIP_STAT_SIZE))
        return archive + ": no entry " + name;
    std::unique_ptr<zip_file_t, int (*)(zip_file_t *)> f(zip_fopen(z.get(), name.c_str(), 0), zip_fclose);
    if (!f)
        return archive + ": cannot read " + name;
    text.resize(size_t(st.size));
    zip_int64_t got = zip_fread(f.get(), text.empty() ? nullptr : &text[0], st.size);
    if (got < 0 || zip_uint64_t(got) != st.size)
        return archive + ": short read of " + name;
    return "";
}

std::string read_catalog(const std::string &archive, std::vector<model_entry> &out)
{
    std::string text;
    std::string err = read_archive_file(archive, "PluginFurnitureCatalog.properties", text);
    if (!err.empty())
        return err;
    std::map<std::string, std::string> kv = parse_properties(text);
    const std::string licence = kv.count("license") ? kv["license"] : "see the archive's LICENSE.TXT";
    std::vector<int> ns;
    for (const auto &p : kv)
        if (p.first.rfind("model#", 0) == 0)
            ns.push_back(std::atoi(p.first.c_str() + 6));
    std::sort(ns.begin(), ns.end());
    for (int n : ns)
        out.push_back(make_entry(kv, std::to_string(n), archive, licence));
    return "";
}

std::string class_map::classify(const std::string &name) const
{
    std::string key = lower(trim(name));
    auto it = by_name.find(key);
    if (it == by_name.end()) {
        size_t sp = key.find_last_of(' ');
        it = by_noun.find(sp == std::string::npos ? key : key.substr(sp + 1));
        if (it == by_noun.end())
            return "";
    }
    return it->second == "-" ? "" : it->second;
}

std::string read_class_map(const std::string &path, class_map &out)
{
    std::ifstream f(path);
    if (!f)
        return path + ": cannot open";
    std::string line;
    for (size_t no = 1; std::getline(f, line); no++) {
        if (line.empty() || line[0] == '#')
            continue;
        std::istringstream in(line);
        std::string kind, key, cls;
        if (!std::getline(in, kind, '\t') || !std::getline(in, key, '\t') || !std::getline(in, cls, '\t'))
            return path + ":" + std::to_string(no) + ": want kind<TAB>key<TAB>class";
        cls = trim(cls);
        if (kind == "name")
            out.by_name[lower(key)] = cls;
        else if (kind == "noun")
            out.by_noun[lower(key)] = cls;
        else
            return path + ":" + std::to_string(no) + ": kind must be name or noun";
    }
    return "";
}

} // namespace hdp_geometry

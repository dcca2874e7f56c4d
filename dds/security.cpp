#include "dds/security.hpp"

#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace formation::dds {

namespace fs = std::filesystem;

std::vector<std::string> security_identities(int robots) {
  std::vector<std::string> names;
  for (int i = 0; i < robots; ++i) {
    names.push_back("agent" + std::to_string(i));
    names.push_back("plant" + std::to_string(i));
  }
  for (const char* n : {"leader", "monitor", "launcher", "formation-fault"}) names.push_back(n);
  return names;
}

std::vector<std::string> security_publish_topics(const std::string& name) {
  std::vector<std::string> topics = {"formation/status", "formation/resend/*"};
  auto robot_of = [&](const char* prefix) {
    const std::string p(prefix);
    return name.compare(0, p.size(), p) == 0 ? name.substr(p.size()) : std::string();
  };
  if (const std::string i = robot_of("agent"); !i.empty()) {
    for (const char* leaf : {"agent_state", "command", "record"})
      topics.push_back("formation/robot" + i + "/" + leaf);
  } else if (const std::string j = robot_of("plant"); !j.empty()) {
    topics.push_back("formation/robot" + j + "/plant_state");
  } else if (name == "leader") {
    topics.push_back("formation/leader");
    topics.push_back("formation/leader_batch");
  } else if (name == "launcher" || name == "formation-fault") {
    topics.push_back("formation/control");
  }
  return topics;
}

SecurityFiles security_files(const fs::path& dir, const std::string& name) {
  const fs::path abs = fs::absolute(dir);
  return {abs / "ca.cert.pem", abs / "identities" / (name + ".cert.pem"),
          abs / "identities" / (name + ".key.pem"), abs / "governance.p7s",
          abs / "permissions.p7s"};
}

void check_security_files(const fs::path& dir, const std::string& name) {
  const SecurityFiles f = security_files(dir, name);
  for (const fs::path& p : {f.ca_cert, f.cert, f.key, f.governance, f.permissions}) {
    if (!fs::is_regular_file(p)) {
      throw std::invalid_argument("security: " + p.string() + " is missing (identity " + name +
                                  "; make the directory with `formation certs " + dir.string() +
                                  " --robots N`, N at least the scenario's robots)");
    }
  }
}

void add_security_properties(eprosima::fastdds::dds::DomainParticipantQos& qos, const fs::path& dir,
                             const std::string& name) {
  check_security_files(dir, name);
  const SecurityFiles f = security_files(dir, name);
  auto& props = qos.properties().properties();
  auto file = [](const fs::path& p) { return "file://" + p.string(); };
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file(f.ca_cert));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(f.cert));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(f.key));
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file(f.ca_cert));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file(f.governance));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file(f.permissions));
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

namespace {

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// Runs an openssl command line; throws with its output on failure.
void openssl(const std::string& args, const fs::path& log) {
  const std::string cmd = "openssl " + args + " >" + quote(log.string()) + " 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    throw std::runtime_error("openssl " + args + " failed: " + text.str());
  }
}

constexpr const char* kDomains =
    "<domains><id_range><min>0</min><max>232</max></id_range></domains>";

std::string governance_xml() {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/"
       "omg_shared_ca_governance.xsd\">\n"
       "  <domain_access_rules>\n"
       "    <domain_rule>\n"
       "      "
    << kDomains
    << "\n"
       "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
       "      <enable_join_access_control>true</enable_join_access_control>\n"
       "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
       "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
       "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
       "      <topic_access_rules>\n"
       "        <topic_rule>\n"
       "          <topic_expression>*</topic_expression>\n"
       "          <enable_discovery_protection>true</enable_discovery_protection>\n"
       "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
       "          <enable_read_access_control>true</enable_read_access_control>\n"
       "          <enable_write_access_control>true</enable_write_access_control>\n"
       "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
       "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
       "        </topic_rule>\n"
       "      </topic_access_rules>\n"
       "    </domain_rule>\n"
       "  </domain_access_rules>\n"
       "</dds>\n";
  return x.str();
}

std::string permissions_xml(const std::vector<std::string>& names) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-Security/20170801/"
       "omg_shared_ca_permissions.xsd\">\n"
       "  <permissions>\n";
  const char* partitions = "<partitions><partition>*</partition></partitions>";
  for (const std::string& name : names) {
    x << "    <grant name=\"" << name << "\">\n"
      << "      <subject_name>CN=" << name << ",O=Formation</subject_name>\n"
      << "      <validity><not_before>2020-01-01T00:00:00</not_before>"
         "<not_after>2036-01-01T00:00:00</not_after></validity>\n"
      << "      <allow_rule>\n        " << kDomains << "\n        <publish><topics>";
    for (const std::string& t : security_publish_topics(name)) x << "<topic>" << t << "</topic>";
    x << "</topics>" << partitions << "</publish>\n"
      << "        <subscribe><topics><topic>*</topic></topics>" << partitions << "</subscribe>\n"
      << "      </allow_rule>\n"
      << "      <default>DENY</default>\n"
      << "    </grant>\n";
  }
  x << "  </permissions>\n</dds>\n";
  return x.str();
}

}  // namespace

void make_security_dir(const fs::path& dir, int robots) {
  if (robots < 1) throw std::invalid_argument("formation certs: --robots must be at least 1");
  if (fs::exists(dir / "ca.cert.pem"))
    throw std::invalid_argument("formation certs: " + dir.string() + " already holds a CA");
  fs::create_directories(dir / "identities");
  const fs::path log = dir / "openssl.log";
  const std::string ca_key = quote((dir / "ca.key.pem").string());
  const std::string ca_cert = quote((dir / "ca.cert.pem").string());
  openssl("ecparam -name prime256v1 -genkey -noout -out " + ca_key, log);
  openssl("req -x509 -new -sha256 -days 3650 -subj '/O=Formation/CN=Formation CA' -key " + ca_key +
              " -out " + ca_cert,
          log);
  long serial = 1;
  for (const std::string& name : security_identities(robots)) {
    const fs::path base = dir / "identities" / name;
    const std::string key = quote(base.string() + ".key.pem");
    const std::string csr = quote(base.string() + ".csr");
    openssl("ecparam -name prime256v1 -genkey -noout -out " + key, log);
    openssl("req -new -sha256 -subj " + quote("/O=Formation/CN=" + name) + " -key " + key +
                " -out " + csr,
            log);
    openssl("x509 -req -sha256 -days 3650 -set_serial " + std::to_string(++serial) + " -in " + csr +
                " -CA " + ca_cert + " -CAkey " + ca_key + " -out " +
                quote(base.string() + ".cert.pem"),
            log);
    fs::remove(base.string() + ".csr");
  }
  auto sign = [&](const std::string& xml, const char* stem) {
    const fs::path in = dir / (std::string(stem) + ".xml");
    std::ofstream(in) << xml;
    openssl("smime -sign -text -in " + quote(in.string()) + " -out " +
                quote((dir / (std::string(stem) + ".p7s")).string()) + " -signer " + ca_cert +
                " -inkey " + ca_key,
            log);
  };
  sign(governance_xml(), "governance");
  sign(permissions_xml(security_identities(robots)), "permissions");
  fs::remove(log);
}

}  // namespace formation::dds

// XmlEscape: `text` with & < > " escaped, for XML attribute values and text
// (the SVG plots, the VTK XML files). Header-only: no library to link.

#ifndef EDDY_CLIENT_COMMON_XML_ESCAPE_H_
#define EDDY_CLIENT_COMMON_XML_ESCAPE_H_

#include <string>

namespace eddy::client {

inline std::string XmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace eddy::client

#endif  // EDDY_CLIENT_COMMON_XML_ESCAPE_H_

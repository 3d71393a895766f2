// The BehaviorTree.CPP v4 XML loader: valid documents, ports and blackboard references, SubTree
// remapping, the TreeNodesModel writer, and malformed files with their messages and lines.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "fake_nodes.hpp"

namespace safeform::behavior::test {
namespace {

using ::testing::HasSubstr;

std::string fmt_line(int line) {
  return "test.xml:" + std::to_string(line) + ":";
}

/// A condition with one port of each type; it succeeds when d_min > limit and records its inputs.
struct Seen {
  double d_min = 0.0;
  int count = 0;
  bool flag = false;
  std::string label;
  int ticks = 0;
};

class Threshold final : public ConditionNode {
 public:
  Threshold(const std::string& name, NodeConfig config, Seen* seen)
      : ConditionNode(name, std::move(config)), seen_(seen) {}
  static PortList provided_ports() {
    return {input_port<double>("d_min", "0.4", "minimum distance [m]").within(kNonNegative),
            input_port<int>("count", "number of things").within({-10.0, 10.0, false, false}),
            input_port<bool>("flag", "false", "a flag"),
            input_port<std::string>("label", "none", "a label"),
            output_port<double>("out", "twice d_min")};
  }

 private:
  NodeStatus tick() override {
    seen_->d_min = require_input<double>("d_min");
    seen_->count = require_input<int>("count");
    seen_->flag = require_input<bool>("flag");
    seen_->label = require_input<std::string>("label");
    ++seen_->ticks;
    set_output("out", 2.0 * seen_->d_min);
    return seen_->d_min > 0.5 ? NodeStatus::Success : NodeStatus::Failure;
  }
  Seen* seen_;
};

struct Loader {
  Seen seen;
  Scripts scripts;
  Factory factory;
  Loader() {
    factory.register_node_type<Threshold>("Threshold", &seen);
    factory.register_node_type<ScriptedAction>("Act", &scripts);
  }
  Tree load(const std::string& xml, std::string_view tree = {}) {
    factory.register_trees_from_text(xml, "test.xml");
    return factory.create_tree(tree);
  }
};

TEST(XmlLoader, CompactAndExplicitFormsWithLiteralsAndDefaults) {
  Loader l;
  Tree tree = l.load(R"(<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence name="both">
      <Threshold name="Compact?" count="3"/>
      <Condition ID="Threshold" name="Explicit?" d_min="0.7" count="-2" flag="TRUE" label="hi"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel><Condition ID="Whatever"/></TreeNodesModel>
</root>)");
  EXPECT_EQ(tree.tick_once(), NodeStatus::Failure);  // compact: default d_min 0.4 fails
  EXPECT_EQ(l.seen.d_min, 0.4);
  EXPECT_EQ(l.seen.count, 3);
  EXPECT_FALSE(l.seen.flag);
  EXPECT_EQ(l.seen.label, "none");
  EXPECT_EQ(tree.nodes()[1]->name(), "Compact?");
  EXPECT_EQ(tree.nodes()[2]->name(), "Explicit?");
  EXPECT_EQ(tree.nodes()[0]->name(), "both");
}

TEST(XmlLoader, BlackboardReferencesReadAndWrite) {
  Loader l;
  Tree tree = l.load(R"(<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Threshold d_min="{ distance }" count="{count}" flag="{=}" out="{doubled}"/>
  </BehaviorTree>
</root>)");
  tree.root_blackboard()->set("distance", 0.9);
  tree.root_blackboard()->set("count", 5);
  tree.root_blackboard()->set("flag", true);
  EXPECT_EQ(tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(l.seen.d_min, 0.9);
  EXPECT_EQ(l.seen.count, 5);
  EXPECT_TRUE(l.seen.flag);
  EXPECT_EQ(tree.root_blackboard()->get<double>("doubled"), 1.8);
  // A string entry converts to the port's type; a missing entry is a clear error at tick time.
  tree.root_blackboard()->set("distance", std::string("0.2"));
  EXPECT_EQ(tree.tick_once(), NodeStatus::Failure);
  // A blackboard number outside the port's range is an error at tick time, naming node and entry.
  tree.root_blackboard()->set("distance", -0.5);
  EXPECT_THAT([&] { (void)tree.tick_once(); },
              ::testing::ThrowsMessage<Error>(HasSubstr(
                  "test.xml:3: node 'Threshold' (Threshold): input port [d_min]: blackboard entry "
                  "'distance' is -0.5, outside [0, inf)")));
  Tree missing = l.factory.create_tree("Main");
  try {
    (void)missing.tick_once();
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("test.xml:3:"));
    EXPECT_THAT(e.what(), HasSubstr("[d_min]"));
  }
}

TEST(XmlLoader, SubTreeRemappingLiteralsAndAutoremap) {
  Loader l;
  Tree tree = l.load(R"(<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <SubTree ID="Check" name="first" limit="{parent_distance}" count="7"/>
      <SubTree ID="Auto" _autoremap="true"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Check">
    <Threshold d_min="{limit}" count="{count}" out="{result}"/>
  </BehaviorTree>
  <BehaviorTree ID="Auto">
    <Threshold d_min="{shared}" count="1" out="{auto_out}"/>
  </BehaviorTree>
</root>)");
  tree.root_blackboard()->set("parent_distance", 0.6);
  tree.root_blackboard()->set("shared", 0.8);
  EXPECT_EQ(tree.tick_once(), NodeStatus::Success);
  EXPECT_EQ(l.seen.d_min, 0.8);  // the autoremapped subtree ran last
  EXPECT_EQ(tree.root_blackboard()->get<double>("auto_out"), 1.6);
  // "result" was written into the Check instance's own blackboard, not the parent's.
  EXPECT_EQ(tree.root_blackboard()->find("result"), nullptr);
  EXPECT_THAT(tree.structure(), HasSubstr("Check \"first\""));
  EXPECT_THAT(tree.structure(), HasSubstr("    Threshold count={count} d_min={limit}"));
}

TEST(XmlLoader, MainTreeSelectionAndIncludes) {
  const auto dir = std::filesystem::temp_directory_path() / "safeform_xml_include_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "sub.xml") << R"(<root BTCPP_format="4">
  <BehaviorTree ID="Leaf"><AlwaysFailure/></BehaviorTree>
</root>)";
  std::ofstream(dir / "main.xml") << R"(<root BTCPP_format="4" main_tree_to_execute="Top">
  <include path="sub.xml"/>
  <BehaviorTree ID="Top"><Inverter><SubTree ID="Leaf"/></Inverter></BehaviorTree>
</root>)";
  Factory factory;
  factory.register_trees_from_file(dir / "main.xml");
  EXPECT_EQ(factory.tree_ids(), (std::vector<std::string>{"Leaf", "Top"}));
  Tree tree = factory.create_tree();  // main_tree_to_execute
  EXPECT_EQ(tree.tick_once(), NodeStatus::Success);
  std::filesystem::remove_all(dir);
}

TEST(XmlLoader, ADefaultOutsideItsPortsRangeIsARegistrationError) {
  Factory factory;
  EXPECT_THAT(
      [&] {
        factory.register_simple_action(
            "Negative", [](TreeNode&) { return NodeStatus::Success; },
            {input_port<double>("length_m", "-1", "a length [m]").within(kNonNegative)});
      },
      ::testing::ThrowsMessage<Error>(
          HasSubstr("node Negative: default '-1' of port [length_m] is outside [0, inf)")));
}

TEST(XmlLoader, MainTreeProblemsAndMissingIncludesNameTheLine) {
  const auto expect_error = [](const std::string& xml, const std::string& message) {
    Loader l;
    try {
      (void)l.load(xml);  // main_tree_to_execute, or the only tree
      FAIL() << "loaded: " << xml;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(message)) << e.what();
    }
  };
  // The <root> line names the file's main-tree problems.
  expect_error("<root BTCPP_format=\"4\">\n<TreeNodesModel/>\n</root>",
               "test.xml:1: no <BehaviorTree> is defined");
  expect_error(
      "\n<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"A\"><AlwaysSuccess/></BehaviorTree>\n"
      "<BehaviorTree ID=\"B\"><AlwaysSuccess/></BehaviorTree>\n</root>",
      "test.xml:2: 2 trees are loaded (A, B) and <root> names none in main_tree_to_execute");
  expect_error(
      "<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\">\n"
      "<BehaviorTree ID=\"A\"><AlwaysSuccess/></BehaviorTree>\n</root>",
      "test.xml:1: main_tree_to_execute=\"Main\": no tree with that ID is loaded (loaded: A)");
  // A NUL byte is named as such (tinyxml2 reports a malformed attribute).
  using namespace std::string_literals;
  expect_error(
      "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"A\">\n<AlwaysSuccess name=\"a\0b\"/>\n"
      "</BehaviorTree>\n</root>"s,
      "test.xml:3: a NUL byte (0x00): not a text file");
  // A missing include names the including file and line, then the missing file.
  expect_error(
      "<root BTCPP_format=\"4\">\n<include path=\"no_such_file.xml\"/>\n"
      "<BehaviorTree ID=\"A\"><AlwaysSuccess/></BehaviorTree>\n</root>",
      "test.xml:2: <include path=\"no_such_file.xml\">: ./no_such_file.xml: cannot read the file");
  // A path the file system cannot resolve (a name longer than it allows; found by tree_fuzz,
  // which it aborted) is an error naming the line.
  expect_error("<root BTCPP_format=\"4\">\n<include path=\"trees/" + std::string(5000, 'x') +
                   "\"/>\n<BehaviorTree ID=\"A\"><AlwaysSuccess/></BehaviorTree>\n</root>",
               "xxx\">: cannot resolve the path: File name too long");
  expect_error("<root BTCPP_format=\"4\">\n<include path=\"" + std::string(300, 'y') +
                   "/a.xml\"/>\n"
                   "<BehaviorTree ID=\"A\"><AlwaysSuccess/></BehaviorTree>\n</root>",
               "test.xml:2: <include path=\"yyy");
}

// A chain of `trees` trees, each a SubTree of the next, one per line after the first.
std::string subtree_chain(int trees) {
  std::string xml = "<root BTCPP_format=\"4\" main_tree_to_execute=\"T0\">\n";
  for (int k = 0; k + 1 < trees; ++k) {
    xml += "<BehaviorTree ID=\"T" + std::to_string(k) + "\"><SubTree ID=\"T" +
           std::to_string(k + 1) + "\"/></BehaviorTree>\n";
  }
  xml += "<BehaviorTree ID=\"T" + std::to_string(trees - 1) +
         "\"><AlwaysSuccess/></BehaviorTree>\n</root>";
  return xml;
}

TEST(XmlLoader, DeepTreesBuildUpToTheLimitAndAreRefusedPastItWithTheirLine) {
  // Each tree of the chain adds one level (its root: the SubTree instance of the next); tree k is
  // on line k + 2.
  {
    Factory factory;
    factory.register_trees_from_text(subtree_chain(kMaxTreeDepth), "test.xml");
    EXPECT_EQ(factory.create_tree().tick_once(), NodeStatus::Success);
  }
  // 16,000 trees crashed the builder by unbounded recursion.
  Factory factory;
  factory.register_trees_from_text(subtree_chain(16000), "test.xml");
  try {
    (void)factory.create_tree();
    FAIL() << "a 16,000-tree chain was built";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(fmt_line(kMaxTreeDepth + 2)));
    EXPECT_THAT(e.what(), HasSubstr("nests deeper than 1000 nodes"));
    EXPECT_THAT(e.what(), HasSubstr("T0 -> T1 -> T2 -> ... -> T998 -> T999 -> T1000 (1001 trees)"));
  }
  // One file nests its elements at most kMaxElementDepth deep below <BehaviorTree>.
  const auto nested = [](int depth) {
    std::string xml = "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n";
    for (int k = 0; k + 1 < depth; ++k) xml += "<Inverter>\n";
    xml += "<AlwaysFailure/>\n";
    for (int k = 0; k + 1 < depth; ++k) xml += "</Inverter>\n";
    return xml + "</BehaviorTree>\n</root>";
  };
  Factory deep;
  deep.register_trees_from_text(nested(kMaxElementDepth), "test.xml");
  EXPECT_NE(deep.create_tree().tick_once(), NodeStatus::Running);
  Factory deeper;
  try {
    deeper.register_trees_from_text(nested(kMaxElementDepth + 1), "test.xml");
    FAIL() << "elements nested past the limit were read";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("test.xml:"));
    EXPECT_THAT(e.what(), HasSubstr("nest deeper than 97 levels"));
  }
}

TEST(XmlLoader, MissingFormatOnlyWarns) {
  Factory factory;
  factory.register_trees_from_text("<root><BehaviorTree><AlwaysSuccess/></BehaviorTree></root>",
                                   "old.xml");
  ASSERT_EQ(factory.warnings().size(), 1U);
  EXPECT_THAT(factory.warnings()[0], HasSubstr("old.xml:1:"));
  EXPECT_EQ(factory.create_tree().tick_once(), NodeStatus::Success);
}

TEST(XmlLoader, TreeNodesModelListsCustomNodesOnly) {
  Loader l;
  const std::string xml = l.factory.tree_nodes_model_xml();
  EXPECT_THAT(xml, HasSubstr("<root BTCPP_format=\"4\">"));
  EXPECT_THAT(xml, HasSubstr("<Condition ID=\"Threshold\">"));
  EXPECT_THAT(
      xml, HasSubstr("<input_port name=\"d_min\" type=\"double\" default=\"0.4\">minimum distance "
                     "[m]; in [0, inf)</input_port>"));
  EXPECT_THAT(xml, HasSubstr("<output_port name=\"out\" type=\"double\">"));
  EXPECT_THAT(xml, HasSubstr("<Action ID=\"Act\"/>"));
  EXPECT_EQ(xml.find("Sequence"), std::string::npos);
  // The model is itself a loadable document (no trees in it).
  Factory other;
  EXPECT_NO_THROW(other.register_trees_from_text(xml, "model.xml"));
}

/// A malformed document, the message it must produce and the line it must name.
struct Malformed {
  const char* label;
  const char* xml;
  const char* message;
  int line;
};

class XmlLoaderRejects : public ::testing::TestWithParam<Malformed> {};

TEST_P(XmlLoaderRejects, WithMessageAndLine) {
  const Malformed& c = GetParam();
  Loader l;
  try {
    (void)l.load(c.xml, "Main");
    FAIL() << c.label << ": loaded";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(fmt_line(c.line))) << c.label << ": " << e.what();
    EXPECT_THAT(e.what(), HasSubstr(c.message)) << c.label;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, XmlLoaderRejects,
    ::testing::Values(
        Malformed{"unclosed element",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n<Sequence>\n</root>",
                  "malformed XML", 3},  // tinyxml2 names the unclosed element's line
        Malformed{"wrong root", "<tree BTCPP_format=\"4\">\n</tree>",
                  "must have a root node called <root>", 1},
        Malformed{"format 3", "<root BTCPP_format=\"3\">\n</root>",
                  "BTCPP_format=\"3\" is not supported", 1},
        Malformed{"unknown node",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n<Sequence>\n<Foo/>\n"
                  "</Sequence>\n</BehaviorTree>\n</root>",
                  "node not recognized: Foo", 4},
        Malformed{"question mark in ID",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Condition ID=\"ObstacleTooClose?\"/>\n</BehaviorTree>\n</root>",
                  "node not recognized: ObstacleTooClose?", 3},
        Malformed{"undeclared port",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Threshold count=\"1\" dmin=\"0.4\"/>\n</BehaviorTree>\n</root>",
                  "a port with name [dmin] is found in the XML", 3},
        Malformed{"control without children",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n<Fallback/>\n"
                  "</BehaviorTree>\n</root>",
                  "control node Fallback needs at least one child", 3},
        Malformed{"condition with a child",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n<Threshold count=\"1\">\n"
                  "<AlwaysSuccess/>\n</Threshold>\n</BehaviorTree>\n</root>",
                  "Condition Threshold must have no children, has 1", 3},
        Malformed{"two roots in a tree",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n<AlwaysSuccess/>\n"
                  "<AlwaysFailure/>\n</BehaviorTree>\n</root>",
                  "must have exactly one child, has 2", 2},
        Malformed{"literal that does not parse",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n\n"
                  "<Threshold count=\"1\" d_min=\"0.4m\"/>\n</BehaviorTree>\n</root>",
                  "port [d_min] of Threshold: '0.4m' is not a valid double", 4},
        Malformed{"int literal",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Threshold count=\"2.5\"/>\n</BehaviorTree>\n</root>",
                  "'2.5' is not a valid int", 3},
        Malformed{"bool literal",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Threshold count=\"2\" flag=\"yes\"/>\n</BehaviorTree>\n</root>",
                  "'yes' is not a valid bool", 3},
        Malformed{"missing required port",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Threshold/>\n</BehaviorTree>\n</root>",
                  "Threshold needs input port [count], which has no default", 3},
        Malformed{"output port literal",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Threshold count=\"1\" out=\"3\"/>\n</BehaviorTree>\n</root>",
                  "output port [out] of Threshold must name a blackboard key", 3},
        Malformed{"script attribute",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<AlwaysSuccess _skipIf=\"x == 1\"/>\n</BehaviorTree>\n</root>",
                  "attribute [_skipIf] holds a script", 3},
        Malformed{"ID in the compact form",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<AlwaysSuccess ID=\"AlwaysSuccess\"/>\n</BehaviorTree>\n</root>",
                  "attribute [ID] is not allowed", 3},
        Malformed{"explicit form without ID",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Action name=\"x\"/>\n</BehaviorTree>\n</root>",
                  "<Action> needs an ID", 3},
        Malformed{"subtree cycle",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n<SubTree ID=\"A\"/>\n"
                  "</BehaviorTree>\n<BehaviorTree ID=\"A\">\n<Sequence>\n<SubTree ID=\"B\"/>\n"
                  "</Sequence>\n</BehaviorTree>\n<BehaviorTree ID=\"B\">\n<SubTree ID=\"A\"/>\n"
                  "</BehaviorTree>\n</root>",
                  "makes a cycle: Main -> A -> B -> A", 11},
        Malformed{"port value below its range",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Threshold count=\"1\" d_min=\"-1\"/>\n</BehaviorTree>\n</root>",
                  "port [d_min] of Threshold: -1 is outside [0, inf)", 3},
        Malformed{"inf for a finite port",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Threshold count=\"1\" d_min=\"inf\"/>\n</BehaviorTree>\n</root>",
                  "port [d_min] of Threshold: inf is outside [0, inf)", 3},
        Malformed{"int port value above its range",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Threshold count=\"11\"/>\n</BehaviorTree>\n</root>",
                  "port [count] of Threshold: 11 is outside [-10, 10]", 3},
        Malformed{"nan port value",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Threshold count=\"1\" d_min=\"nan\"/>\n</BehaviorTree>\n</root>",
                  "port [d_min] of Threshold: 'nan' is not a valid double", 3},
        Malformed{"unknown subtree",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<SubTree ID=\"Nope\"/>\n</BehaviorTree>\n</root>",
                  "no tree with that ID is loaded", 3},
        Malformed{
            "duplicate tree",
            "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
            "<AlwaysSuccess/>\n</BehaviorTree>\n<BehaviorTree ID=\"Main\">\n<AlwaysSuccess/>\n"
            "</BehaviorTree>\n</root>",
            "tree 'Main' is defined twice", 5},
        Malformed{"key bound with two types",
                  "<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n"
                  "<Sequence>\n<Threshold count=\"{x}\"/>\n<Threshold count=\"1\" d_min=\"{x}\"/>\n"
                  "</Sequence>\n</BehaviorTree>\n</root>",
                  "binds blackboard key 'x' as double, but another port binds it as int", 5}),
    [](const ::testing::TestParamInfo<Malformed>& param_info) {
      std::string name = param_info.param.label;
      for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      }
      return name;
    });

}  // namespace
}  // namespace safeform::behavior::test

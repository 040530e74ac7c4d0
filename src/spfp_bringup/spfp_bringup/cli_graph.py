"""The commands on the running graph, with ros2cli's arguments and output where they overlap: `param
get|list|dump|set`, `constraint set`, `topic list|echo|hz`, `node list`. Exit 2 on an unknown node, an
unset parameter or a rejected value (ros2cli exits 0 on a rejection)."""

from __future__ import annotations

import argparse

from .usage import UsageError


def _printed(result: tuple[int, str]) -> int:
    code, text = result
    if text:
        print(text)
    return code


def cmd_param(args: argparse.Namespace) -> int:
    from . import param_tool as pt

    if args.verb == "get":
        return _printed(pt.get_parameter(args.node, args.name, args.hide_type, args.timeout))
    if args.verb == "list":
        return _printed(pt.list_parameters(args.node, args.param_type, args.param_prefixes, args.timeout))
    if args.verb == "dump":
        code, text = pt.dump_parameters(args.node, args.timeout)
        print(text, end="" if code == 0 else "\n")
        return code
    return _printed(pt.set_parameter(args.node, args.name, args.value, args.timeout))


def cmd_constraint(args: argparse.Namespace) -> int:
    from .param_tool import set_parameter

    return _printed(set_parameter(args.node, "constraint", args.name, args.timeout))


def cmd_node(args: argparse.Namespace) -> int:
    from .topic_tool import node_list

    print(node_list(args.all, args.count_nodes, args.spin_time))
    return 0


def cmd_topic(args: argparse.Namespace) -> int:
    from . import topic_tool as tt

    if args.verb == "list":
        print(tt.topic_list(args.show_types, args.count_topics, args.include_hidden_topics, args.spin_time))
        return 0
    topic = args.topic_name if args.topic_name.startswith("/") else "/" + args.topic_name
    try:
        if args.verb == "hz":
            if args.window < 2:
                raise UsageError(f"--window must be at least 2, got {args.window}")
            return tt.hz(topic, args.window, args.timeout)
        if args.truncate_length < 0:
            raise UsageError(f"--truncate-length must be >= 0, got {args.truncate_length}")
        truncate = None if args.full_length else args.truncate_length
        return tt.echo(topic, args.message_type, args.once, args.field, args.csv, truncate, args.no_arr, args.timeout)
    except tt.TopicError as err:
        raise UsageError(str(err)) from None


def _timeout(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--timeout", type=float, default=3.5, metavar="S", help=f"wait at most S seconds for {what}")


def _spin_time(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "-s", "--spin-time", type=float, default=0.6, metavar="S",
        help="the least time given to discovery, until the graph has also been unchanged for 0.3 s (default 0.6)",
    )  # fmt: skip


def add_parsers(sub: argparse._SubParsersAction) -> None:
    pa = sub.add_parser("param", help="get, list, dump or set the nodes' parameters (like `ros2 param`)")
    psub = pa.add_subparsers(dest="verb", required=True, metavar="VERB")
    pg = psub.add_parser("get", help="a parameter's value, as `ros2 param get` prints it")
    pg.add_argument("node", help="node name, e.g. /unicycle_controller")
    pg.add_argument("name", help="parameter name, e.g. constraint")
    pg.add_argument("--hide-type", action="store_true", help="print the value only")
    pl = psub.add_parser("list", help="the parameters of one node, or of every node under its name")
    pl.add_argument("node", nargs="?", help="node name (default: every node)")
    pl.add_argument("--param-type", action="store_true", help="also each parameter's type")
    pl.add_argument("--param-prefixes", nargs="+", default=[], metavar="P", help="only names with these prefixes")
    pd = psub.add_parser("dump", help="a node's parameters as a parameters file (YAML, for --params-file)")
    pd.add_argument("node", help="node name")
    ps = psub.add_parser("set", help="set a parameter (exit 2 if the node rejects it; nothing changes then)")
    ps.add_argument("node", help="node name")
    ps.add_argument("name", help="parameter name")
    ps.add_argument("value", help="the value, parsed as YAML (0.3, [0.35, 0.4], true, periodic)")
    for p in (pg, pl, pd, ps):
        _timeout(p, "the node and its answer")
        p.set_defaults(func=cmd_param)

    co = sub.add_parser("constraint", help="switch the synchronization constraint of the running team")
    csub = co.add_subparsers(dest="verb", required=True, metavar="VERB")
    cs = csub.add_parser("set", help="switch the team to the constraint NAME (both controllers, the same step)")
    cs.add_argument("name", help="a constraint of the running scenario (the paper's: line, circle, periodic, velocity)")
    cs.add_argument("--node", default="/manipulator_controller", metavar="NODE", help="either controller (both switch)")
    _timeout(cs, "the node and its answer")
    cs.set_defaults(func=cmd_constraint)

    to = sub.add_parser("topic", help="list the topics, print a topic's messages or its rate (like `ros2 topic`)")
    tsub = to.add_subparsers(dest="verb", required=True, metavar="VERB")
    tl = tsub.add_parser("list", help="every topic on the graph")
    tl.add_argument("-t", "--show-types", action="store_true", help="also each topic's type")
    tl.add_argument("-c", "--count-topics", action="store_true", help="only how many topics there are")
    tl.add_argument("--include-hidden-topics", action="store_true", help="also hidden topics")
    _spin_time(tl)
    tl.set_defaults(func=cmd_topic)
    te = tsub.add_parser("echo", help="print a topic's messages (YAML and ---) until Ctrl-C")
    te.add_argument("topic_name", help="topic, e.g. /unicycle/path_state")
    te.add_argument("message_type", nargs="?", help="its type, e.g. spfp_msgs/msg/PathState (default: from the graph)")
    te.add_argument("--once", action="store_true", help="print the first message and exit")
    te.add_argument("--field", metavar="A.B", help="print only this field of each message (a.b for nested ones)")
    te.add_argument("--csv", action="store_true", help="each message as one line of comma-separated values")
    te.add_argument("--no-arr", action="store_true", help="arrays as their type and length only")
    te.add_argument("-f", "--full-length", action="store_true", help="arrays and strings in full")
    te.add_argument(
        "-l", "--truncate-length", type=int, default=128, metavar="N", help="cut arrays and strings after this many"
    )
    _timeout(te, "a publisher, when the type is not given")
    te.set_defaults(func=cmd_topic)
    th = tsub.add_parser("hz", help="a topic's message rate (wall clock) once a second, until Ctrl-C")
    th.add_argument("topic_name", help="topic, e.g. /unicycle/path_state")
    th.add_argument(
        "-w", "--window", type=int, default=10000, metavar="N", help="the rate over the last N messages (default 10000)"
    )
    _timeout(th, "a publisher")
    th.set_defaults(func=cmd_topic)

    no = sub.add_parser("node", help="list the nodes on the graph (like `ros2 node list`)")
    nsub = no.add_subparsers(dest="verb", required=True, metavar="VERB")
    nl = nsub.add_parser("list", help="every node's full name")
    nl.add_argument("-a", "--all", action="store_true", help="also hidden nodes")
    nl.add_argument("-c", "--count-nodes", action="store_true", help="only how many nodes there are")
    _spin_time(nl)
    nl.set_defaults(func=cmd_node)

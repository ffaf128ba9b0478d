"""The robot side: hand descriptions, human-to-robot mapping, wire protocol, client, safety."""

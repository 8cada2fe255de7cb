#!/usr/bin/env python3
"""Replaces the section of a Markdown file between <!-- NAME --> and
<!-- /NAME --> with the text given (markers included), or appends it.
Usage: scripts/replace_section.py FILE NAME SECTION_TEXT"""
import re
import sys

path, name, section = sys.argv[1], sys.argv[2], sys.argv[3]
text = open(path).read()
pattern = r'<!-- %s -->.*?<!-- /%s -->' % (re.escape(name), re.escape(name))
if re.search(pattern, text, flags=re.S):
    text = re.sub(pattern, lambda m: section, text, flags=re.S)
else:
    text = text.rstrip('\n') + '\n\n' + section + '\n'
open(path, 'w').write(text)

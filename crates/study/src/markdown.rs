//! The few Markdown pieces the reproduction's report is made of, each rendering itself.

use std::fmt;

/// A block of a document; every block is followed by a blank line.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Block {
    /// A paragraph of text (already Markdown).
    Paragraph(String),
    /// An image of the output directory: `![name](name.png)`.
    Figure(&'static str),
    /// A table.
    Table(Table),
    /// A bulleted list, one item a line.
    List(Vec<String>),
}

impl From<Table> for Block {
    fn from(table: Table) -> Self {
        Block::Table(table)
    }
}

impl fmt::Display for Block {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Block::Paragraph(text) => writeln!(f, "{text}")?,
            Block::Figure(name) => writeln!(f, "![{name}]({name}.png)")?,
            Block::Table(table) => write!(f, "{table}")?,
            Block::List(items) => {
                for item in items {
                    writeln!(f, "- {item}")?;
                }
            }
        }
        writeln!(f)
    }
}

/// A paragraph block.
pub(crate) fn paragraph(text: impl Into<String>) -> Block {
    Block::Paragraph(text.into())
}

/// A table: a header row, then one row per entry. A `|` inside a cell is written `/`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with these column headings.
    pub(crate) fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Self {
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row.
    pub(crate) fn row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        self.rows.push(cells.into_iter().map(Into::into).collect());
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // An empty heading (the corner above a column of row names) is one space wide.
        write!(f, "|")?;
        for h in &self.header {
            if h.is_empty() {
                write!(f, " |")?;
            } else {
                write!(f, " {} |", h.replace('|', "/"))?;
            }
        }
        writeln!(f)?;
        writeln!(f, "|{}", "---|".repeat(self.header.len()))?;
        for row in &self.rows {
            let cells: Vec<String> = row.iter().map(|c| c.replace('|', "/")).collect();
            writeln!(f, "| {} |", cells.join(" | "))?;
        }
        Ok(())
    }
}

/// A `## title` and its blocks.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Section {
    /// The heading.
    pub(crate) title: String,
    /// What follows it.
    pub(crate) blocks: Vec<Block>,
}

impl Section {
    /// An empty section.
    pub(crate) fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            blocks: Vec::new(),
        }
    }

    /// Appends a block.
    pub(crate) fn push(&mut self, block: impl Into<Block>) {
        self.blocks.push(block.into());
    }
}

impl fmt::Display for Section {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "## {}\n", self.title)?;
        self.blocks.iter().try_for_each(|b| write!(f, "{b}"))
    }
}

/// A document: a `# title`, blocks before the first section, then the sections.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Document {
    /// The title.
    pub(crate) title: String,
    /// The blocks under the title.
    pub(crate) intro: Vec<Block>,
    /// The sections, in order.
    pub(crate) sections: Vec<Section>,
}

impl fmt::Display for Document {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "# {}\n", self.title)?;
        self.intro.iter().try_for_each(|b| write!(f, "{b}"))?;
        self.sections.iter().try_for_each(|s| write!(f, "{s}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_render_as_markdown_each_followed_by_a_blank_line() {
        let mut table = Table::new(["", "ASLIP", "AASLIP"]);
        table.row(["CoT", "0.1", "a|b"]);
        table.row(["iterations", "3", ""]);
        let mut section = Section::new("Results");
        section.push(Block::Figure("fig1"));
        section.push(table);
        section.push(paragraph("Some text."));
        section.push(Block::List(vec!["one".into(), "two".into()]));
        let doc = Document {
            title: "Report".into(),
            intro: vec![paragraph("Intro.")],
            sections: vec![section, Section::new("Empty")],
        };
        assert_eq!(
            doc.to_string(),
            "# Report\n\nIntro.\n\n## Results\n\n![fig1](fig1.png)\n\n\
             | | ASLIP | AASLIP |\n|---|---|---|\n| CoT | 0.1 | a/b |\n| iterations | 3 |  |\n\n\
             Some text.\n\n- one\n- two\n\n## Empty\n\n"
        );
    }
}

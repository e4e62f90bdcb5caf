fn main() {
    print!("{}", fmi_export::state::markdown_table());
}
